// The gap codes of action elimination (docs/algorithms.md, "Action elimination", step 3): one
// byte per candidate holds its gap below the best, rounded down to a half power of two, so that
// the pass's own threshold, known only after the pass, can decide which gaps prove enough.
#pragma once
#include <bit>
#include <cmath>
#include <cstdint>

namespace apsolve {

inline constexpr int kGapCodeOffset = 130;  // code c stands for a gap of at least 2^((c - 130) / 2)

// 0: no gap recorded (not finite or positive, or below 2^-64.5); else the largest code whose
// gap_floor is at most `gap`.
inline std::uint8_t gap_code(double gap) {
  if (!(gap > 0.0) || !std::isfinite(gap)) return 0;
  // From the bits (a libm frexp per candidate costs a fifth of the pass): gap = 1.m 2^(e - 1023).
  const std::uint64_t b = std::bit_cast<std::uint64_t>(gap);
  const int e = int(b >> 52) - 1023;
  const int half = (b & ((std::uint64_t{1} << 52) - 1)) >= 0x6A09E667F3BCDull ? 1 : 0;  // 1.m >= sqrt(2)
  const int c = 2 * e + half + kGapCodeOffset;
  return c < 1 ? 0 : static_cast<std::uint8_t>(c > 255 ? 255 : c);  // capped down: still a floor
}

inline double gap_floor(std::uint8_t code) { return std::exp2((int(code) - kGapCodeOffset) / 2.0); }

}  // namespace apsolve
