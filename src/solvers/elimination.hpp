// The gap codes of action elimination (docs/algorithms.md, "Action elimination", step 3): one
// byte per candidate holds its gap below the best, rounded down to a half power of two, so that
// the pass's own threshold, known only after the pass, can decide which gaps prove enough.
#pragma once
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>

namespace apsolve {

inline constexpr int kGapCodeOffset = 130;  // code c stands for a gap of at least 2^((c - 130) / 2)

// 0: no gap recorded (not finite or positive, or below 2^-64.5); else the largest code whose
// gap_floor is at most `gap`.
inline std::uint8_t gap_code(double gap) {
  // From the bits, without branches (the best candidate's gap is 0 at an unpredictable place,
  // and a libm frexp per candidate costs a fifth of the pass): gap = 1.m 2^(e - 1023).
  // Positive finite gaps (subnormals included) are the bit patterns in (0, +inf) as integers.
  const std::int64_t b = std::bit_cast<std::int64_t>(gap);
  const bool valid = b > 0 && b < 0x7FF0000000000000ll;
  const int e = int(b >> 52) - 1023;
  const int half = (b & ((std::int64_t{1} << 52) - 1)) >= 0x6A09E667F3BCDll ? 1 : 0;  // 1.m >= sqrt(2)
  const int c = std::clamp(2 * e + half + kGapCodeOffset, 0, 255);  // capped down: still a floor
  return static_cast<std::uint8_t>(c & -int(valid));  // a mask, not a branch
}

inline double gap_floor(std::uint8_t code) { return std::exp2((int(code) - kGapCodeOffset) / 2.0); }

inline bool action_bit(const std::uint8_t* bits, std::uint32_t a) { return bits[a >> 3] >> (a & 7) & 1u; }

// The rows of one phase that an improvement pass does not read (docs/algorithms.md, "Action
// elimination", steps 4 and 5): those eliminated, and, where every incumbent of the state is
// the last pass's choice (so its gap then was at most that pass's tie), those whose gap code
// `skip` marks: recorded gap - skip_allowance > this pass's tie. `next` lowers a skipped
// row's code by the allowance (still a floor of its gap below this pass's best).
struct RowSkips {
  const std::uint8_t *gone, *codes, *chosen;  // B, A, B bytes per state
  const std::uint32_t* incumbents;             // X per state
  std::uint32_t A, B, X;
  bool local = false;  // a last pass to compare with: skip and next hold
  std::array<bool, 256> skip{};
  std::array<std::uint8_t, 256> next{};

  // Whether the pass-local test applies at state s (every incumbent was the last choice).
  bool local_at(std::uint32_t s) const {
    if (!local) return false;
    const std::uint32_t* inc = incumbents + std::uint64_t{s} * X;
    const std::uint8_t* c = chosen + std::uint64_t{s} * B;
    for (std::uint32_t x = 0; x < X; ++x)
      if (!action_bit(c, inc[x])) return false;
    return true;
  }
  bool skipped(std::uint32_t s, std::uint32_t a, bool at_s) const {
    return action_bit(gone + std::uint64_t{s} * B, a) || (at_s && skip[codes[std::uint64_t{s} * A + a]]);
  }
  bool any(std::uint32_t s, bool at_s) const {
    for (std::uint32_t a = 0; a < A; ++a)
      if (skipped(s, a, at_s)) return true;
    return false;
  }
};

}  // namespace apsolve
