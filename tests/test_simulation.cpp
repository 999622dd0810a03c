// apsolve simulate's estimator: the 95% interval of the simulated discounted return covers
// the exact objective of the same policy.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <random>
#include <vector>
#include <stdexcept>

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

// A short horizon leaves the discounted tail out: the verdict compares the exact objective
// with the interval shifted by the tail's range [gamma^H min R, gamma^H max R] / (1 - gamma).
TEST_CASE("simulation verdict: a short horizon is inconclusive, a wrong objective disagrees") {
  const Model m = ref::random_model(10, {2, 3}, {2, 3}, 3, 0.9, 41);
  const SolveResult r = solve_ap_pi(m);
  double min_r = m.reward[0], max_r = m.reward[0];
  for (double x : m.reward) min_r = std::min(min_r, x), max_r = std::max(max_r, x);
  SimulationOptions so;
  so.episodes = 4000, so.horizon = 10, so.seed = 3;
  const SimulationResult sim = simulate(m, r.policy, so);
  const double tail = std::pow(0.9, 10) / (1 - 0.9);
  CHECK(sim.bias_low == doctest::Approx(tail * min_r));
  CHECK(sim.bias_high == doctest::Approx(tail * max_r));
  // The truncated mean misses the tail, gamma^10 E[V(s_10)]: the objective is outside the
  // plain interval (the values are positive here), inside it only with the tail's range.
  CHECK(sim.ci_high < r.objective);
  CHECK(simulation_verdict(sim, r.objective, 0.0) == SimulationVerdict::inconclusive);
  CHECK(simulation_verdict(sim, sim.ci_high + sim.bias_high + 1.0, 0.0) == SimulationVerdict::disagrees);
  CHECK(simulation_verdict(sim, sim.ci_low + sim.bias_low - 1.0, 0.0) == SimulationVerdict::disagrees);
  so.horizon = 400;
  const SimulationResult full = simulate(m, r.policy, so);
  CHECK(simulation_verdict(full, full.mean, 0.0) == SimulationVerdict::agrees);
  CHECK(simulation_verdict(full, full.ci_high + 1.0, 0.0) == SimulationVerdict::disagrees);
}

TEST_CASE("simulation: the stop flag ends it, and episodes x horizon is bounded") {
  const Model m = ref::random_model(10, {2, 3}, {2, 3}, 3, 0.9, 42);
  const SolveResult r = solve_ap_pi(m);
  std::atomic<bool> stop{true};  // set before it starts: no episode runs
  SimulationOptions so;
  so.episodes = 1000, so.horizon = 1000, so.stop = &stop;
  const SimulationResult sim = simulate(m, r.policy, so);
  CHECK(sim.interrupted);
  CHECK(sim.episodes == 0);
  so.stop = nullptr;
  so.episodes = kMaxSimulationSteps / 1000 + 1;
  CHECK_THROWS_AS(simulate(m, r.policy, so), std::invalid_argument);
  so.episodes = 1, so.horizon = UINT64_MAX;
  CHECK_THROWS_AS(simulate(m, r.policy, so), std::invalid_argument);
}

// The returns' histogram: every count exact (a recount of the values kept here), fixed memory,
// growth to both sides; and a simulation counts each completed episode once.
TEST_CASE("simulation: the returns' histogram counts every episode exactly in fixed memory") {
  std::mt19937_64 rng(5);
  std::vector<double> xs;
  ReturnHistogram h;
  for (int i = 0; i < 5000; ++i) {
    // Narrow at first, then wider on both sides (forces merges to the left and the right).
    const double u = double(rng() >> 11) * 0x1.0p-53;
    const double x = i < 300 ? 10 + u : i < 2000 ? 5 + 20 * u : -100 + 400 * u;
    xs.push_back(x), h.add(x);
  }
  const auto bins = h.bins();
  REQUIRE(!bins.empty());
  CHECK(bins.size() <= ReturnHistogram::kBins);
  CHECK(h.count() == xs.size());
  CHECK(h.min() == *std::min_element(xs.begin(), xs.end()));
  CHECK(h.max() == *std::max_element(xs.begin(), xs.end()));
  std::uint64_t total = 0;
  for (const auto& b : bins) {
    const auto in = std::count_if(xs.begin(), xs.end(), [&](double x) { return x >= b.low && x < b.high; });
    CHECK(b.count == static_cast<std::uint64_t>(in));
    total += b.count;
  }
  CHECK(total == xs.size());
  // Before the buffer fills, and with every return equal: one bin holds them all.
  ReturnHistogram same;
  for (int i = 0; i < 10; ++i) same.add(2.5);
  REQUIRE(same.bins().size() == 1);
  CHECK(same.bins()[0].count == 10);
  CHECK((same.bins()[0].low <= 2.5 && 2.5 < same.bins()[0].high));
  CHECK(ReturnHistogram().bins().empty());

  const Model m = ref::random_model(8, {2, 2}, {1, 2}, 3, 0.9, 3);
  SimulationOptions so;
  so.episodes = 700, so.horizon = 50;
  const SimulationResult sim = simulate(m, solve_ap_pi(m).policy, so);
  std::uint64_t counted = 0;
  double sum = 0.0;
  for (const auto& b : sim.returns.bins()) counted += b.count, sum += b.count * 0.5 * (b.low + b.high);
  CHECK(counted == sim.episodes);
  // The bins' midpoints give the mean to within half the widest bin.
  const auto b = sim.returns.bins();
  CHECK(std::abs(sum / double(counted) - sim.mean) <= 0.5 * (b[0].high - b[0].low) + 1e-12);
}
