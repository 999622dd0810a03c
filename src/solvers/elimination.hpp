// The gap codes of action elimination (docs/algorithms.md, "Action elimination", step 3): one
// byte per candidate holds its gap below the best, rounded down to a half power of two, so that
// the pass's own threshold, known only after the pass, can decide which gaps prove enough.
#pragma once
#include <cmath>
#include <cstdint>

namespace apsolve {

inline constexpr int kGapCodeOffset = 130;  // code c stands for a gap of at least 2^((c - 130) / 2)

// 0: no gap recorded (not finite or positive, or below 2^-64.5); else the largest code whose
// gap_floor is at most `gap`.
inline std::uint8_t gap_code(double gap) {
  if (!(gap > 0.0) || !std::isfinite(gap)) return 0;
  int e = 0;
  const double m = std::frexp(gap, &e);  // gap = m 2^e, m in [0.5, 1)
  const int c = 2 * (e - 1) + (m >= 0.70710678118654752 ? 1 : 0) + kGapCodeOffset;
  return c < 1 ? 0 : static_cast<std::uint8_t>(c > 255 ? 255 : c);  // capped down: still a floor
}

inline double gap_floor(std::uint8_t code) { return std::exp2((int(code) - kGapCodeOffset) / 2.0); }

}  // namespace apsolve
