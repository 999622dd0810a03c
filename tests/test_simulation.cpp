// apsolve simulate's estimator: the 95% interval of the simulated discounted return covers
// the exact objective of the same policy.
#include <doctest/doctest.h>

#include "apsolve/simulation.hpp"
#include "apsolve/solvers.hpp"
#include "reference.hpp"

using namespace apsolve;

TEST_CASE("the simulated return's 95% interval covers the exact objective") {
  int covered = 0;
  const int trials = 6;
  for (int k = 0; k < trials; ++k) {
    const Model m = ref::random_model(10, {2, 3}, {2, 3}, 3, 0.9, 40 + k);
    const SolveResult r = solve_ap_pi(m);
    SimulationOptions so;
    so.episodes = 4000;
    so.horizon = 400;
    so.seed = 1000 + k;
    const SimulationResult sim = simulate(m, r.policy, so);
    CHECK(sim.truncation_bound < 1e-10);
    CHECK(sim.std_error > 0);
    CHECK(sim.std_error < 0.1);
    covered += sim.ci_low - sim.truncation_bound <= r.objective && r.objective <= sim.ci_high + sim.truncation_bound;
  }
  // Each interval covers with probability 0.95; all six miss together with tiny probability,
  // and at least five should cover (probability of two or more misses is about 3%).
  CHECK(covered >= 5);
}
