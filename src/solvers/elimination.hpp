// The gap codes of action elimination (docs/algorithms.md, "Action elimination", step 3): one
// byte per candidate holds its gap below the best, rounded down to a half power of two, so that
// the pass's own threshold, known only after the pass, can decide which gaps prove enough.
#pragma once
#include <algorithm>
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

}  // namespace apsolve
