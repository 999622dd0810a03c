// The one tie rule (docs/algorithms.md, "Improvement"), shared by AP-PI's improvement and the
// baselines' standard PI: the incumbent stays unless the max beats it by more than the tie
// tolerance; otherwise the lowest index within the tie tolerance of the max wins.
#include <doctest/doctest.h>

#include <utility>

#include "apsolve/baselines.hpp"
#include "apsolve/model.hpp"

using namespace apsolve;

namespace {

// One state, self-loops, one row per reward: Q(a) = r(a) + gamma V, so Q differences are the
// reward differences.
TransitionMatrix one_state(std::size_t actions) {
  TransitionBuilder b;
  const std::pair<std::uint32_t, double> self[] = {{0u, 1.0}};
  for (std::size_t a = 0; a < actions; ++a) b.add_row(self);
  b.end_state();
  return b.finish();
}

}  // namespace

TEST_CASE("standard PI: the lowest index within the tie tolerance of the max, not the first that beats the incumbent") {
  // gamma = 0.5 and rewards below 0.5 keep |V| < 1, so the tie tolerance is 1e-12 throughout.
  // Action 3 is the max; action 2 is within the tolerance of it, action 1 is not. The former
  // chained rule (q[a] > q[best] + tie from the incumbent 0) went 0 -> 1 -> 3.
  const std::vector<double> r = {0.0, 0.4, 0.4 + 0.8e-12, 0.4 + 1.6e-12};
  const StandardPiResult res = solve_standard_pi(one_state(r.size()), r, 0.5, {});
  REQUIRE(res.outcome.converged());
  CHECK(res.choice[0] == 2);
  // V = r(2) / (1 - gamma), within the certified bound of V* = r(3) / (1 - gamma).
  CHECK(std::abs(res.values[0] - r[3] / 0.5) <= res.outcome.error_bound + 1e-15);
  CHECK(res.outcome.error_bound < 1e-10);
}

TEST_CASE("standard PI: an exact tie keeps the lowest index, a clear winner is taken") {
  const std::vector<double> tie = {0.25, 1.0, 1.0};
  CHECK(solve_standard_pi(one_state(tie.size()), tie, 0.9, {}).choice[0] == 1);
  const std::vector<double> clear = {0.25, 1.0, 1.5};
  const StandardPiResult res = solve_standard_pi(one_state(clear.size()), clear, 0.9, {});
  CHECK(res.choice[0] == 2);
  CHECK(res.values[0] == doctest::Approx(1.5 / 0.1).epsilon(1e-9));
}
