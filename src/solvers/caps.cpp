// Default iteration and sweep caps (docs/algorithms.md, "Stopping rules and caps"): when the
// caller gives none, the caps follow from the tolerance and the contraction modulus gamma^L, so
// that a default solve ends converged or at precision_limit instead of at a fixed cap.
#include <algorithm>
#include <cmath>

#include "apsolve/limits.hpp"
#include "apsolve/solvers.hpp"

namespace apsolve {

namespace {

constexpr std::uint64_t kMinCap = 100;
constexpr double kMargin = 1.25;  // on top of the worst-case count
constexpr std::uint64_t kSlack = 16;
constexpr std::uint64_t kTightenings = 64;  // AP-PI's evaluation-target refinements

double max_abs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

}  // namespace

// With g = gamma^L and R = max |r|, value iteration from W = 0 has ||W_k - W*|| <= g^k R/(1-gamma)
// and its bound g*delta_k/(1-g) is at most (1+g) g^k R / ((1-gamma)(1-g)); k is the smallest
// count that puts this below target, times a margin.
std::uint64_t cycles_to_certify(double discount, std::uint32_t period, double max_abs_reward,
                                double target) {
  const double g = std::pow(discount, double(period));
  if (!(g > 0.0) || !(max_abs_reward > 0.0)) return kMinCap;
  const double start = (1.0 + g) * max_abs_reward / ((1.0 - discount) * (1.0 - g));
  if (start <= target) return kMinCap;
  const double k = std::log(target / start) / std::log(g);
  const double capped = std::min(k * kMargin + double(kSlack), 1e15);
  return std::max<std::uint64_t>(kMinCap, static_cast<std::uint64_t>(std::ceil(capped)));
}

SolveCaps default_caps(const Model& model, double tolerance) {
  return default_caps(model.discount, model.period(), max_abs(model.reward), tolerance);
}

SolveCaps default_caps(double gamma, std::uint32_t L, double R, double tolerance) {
  // The finest target an evaluation aims at: the values' scale times the unit roundoff (below
  // it the solvers stop at precision_limit), or the tolerance when that is coarser.
  const double finest = std::max(std::min(tolerance, R / (1.0 - gamma) * 1e-16), 1e-300);
  SolveCaps caps;
  // AP-VI needs at most value iteration's cycles; AP-PI at most as many improvements (its
  // values dominate value iteration's from the same start), plus the target refinements.
  caps.iterations = cycles_to_certify(gamma, L, R, tolerance) + kTightenings;
  // Every (warm-started) evaluation needs at most the cycles to the finest target.
  caps.sweeps = mul_sat(caps.iterations, cycles_to_certify(gamma, L, R, finest));
  return caps;
}

SolveCaps solve_caps(const Model& model, const Limits& limits) {
  return solve_caps(default_caps(model, limits.tolerance), limits);
}

SolveCaps solve_caps(SolveCaps caps, const Limits& limits) {
  if (limits.max_iterations) caps.iterations = *limits.max_iterations;
  if (limits.max_sweeps) caps.sweeps = *limits.max_sweeps;
  return caps;
}

}  // namespace apsolve
