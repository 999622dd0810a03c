// AP-PI (three evaluations) and AP-VI agree with each other within their certified bounds,
// and with an independent brute-force value iteration on the compact augmented MDP
// (state, phase, previous action) — Theorem 3 — on random models of many shapes.
#include <doctest/doctest.h>

#include "apsolve/solvers.hpp"
#include "reference.hpp"
#include "solver_configs.hpp"

using namespace apsolve;

TEST_CASE("all solver configurations agree with the augmented-MDP optimum within their bounds") {
  struct Shape {
    std::uint32_t S;
    std::vector<std::uint32_t> n, c;
    std::uint32_t succ;
    double g;
  };
  const std::vector<Shape> shapes{
      {5, {2}, {3}, 2, 0.9},                // one factor
      {6, {2, 2}, {2, 3}, 1, 0.95},         // coprime, deterministic
      {6, {2, 2}, {2, 3}, 3, 0.95},         // coprime, stochastic
      {5, {3, 2}, {2, 4}, 2, 0.9},          // non-coprime
      {4, {2, 2, 2}, {1, 2, 4}, 2, 0.8},    // three factors, nested
      {4, {2, 3, 2}, {2, 3, 1}, 3, 0.99},   // discount near 1
      {3, {2, 2, 2, 2}, {1, 2, 3, 2}, 2, 0.7},  // four factors
      {6, {3, 3}, {3, 3}, 4, 0.1},          // equal persistences, discount near 0
  };
  std::uint64_t seed = 100;
  for (const Shape& sh : shapes) {
    const Model m = ref::random_model(sh.S, sh.n, sh.c, sh.succ, sh.g, seed++);
    const std::vector<double> expect = ref::augmented_optimum(m);
    for (const auto& cfg : ref::all_configs()) {
      CAPTURE(cfg.name);
      CAPTURE(seed);
      const SolveResult r = ref::run(cfg, m, 1e-9);
      REQUIRE(r.outcome.converged());
      CHECK(r.outcome.error_bound <= 1e-9);
      for (std::uint32_t s = 0; s < m.num_states(); ++s)
        CHECK(std::abs(r.values[s] - expect[s]) <= r.outcome.error_bound + 1e-11 * (1 + std::abs(expect[s])));
      CHECK(r.objective == doctest::Approx(ref::dot_initial(m, expect)).epsilon(1e-8));
      // The policy's own exact value matches too: the policy is optimal, not just the values.
      SolveOptions o;
      o.evaluation = Evaluation::direct;
      const EvaluationResult ev = evaluate_policy(m, r.policy, evaluation_options(o));
      CHECK(ev.objective == doctest::Approx(ref::dot_initial(m, expect)).epsilon(1e-7));
    }
  }
}

TEST_CASE("an iteration cap is honoured and reported as not converged") {
  const Model m = ref::random_model(8, {2, 2}, {2, 3}, 3, 0.99, 7);
  for (const auto& cfg : ref::all_configs()) {
    CAPTURE(cfg.name);
    SolveOptions o;
    o.evaluation = cfg.evaluation;
    o.limits.tolerance = 1e-10;
    o.limits.max_iterations = 1;
    const SolveResult r = cfg.value_iteration ? solve_ap_vi(m, o) : solve_ap_pi(m, o);
    CHECK(r.outcome.iterations == 1);
    CHECK_FALSE(r.outcome.converged());
    CHECK(r.outcome.status == Status::iteration_limit);
    // The bound is still reported and still holds.
    const std::vector<double> expect = ref::augmented_optimum(m);
    CHECK(std::isfinite(r.outcome.error_bound));
    for (std::uint32_t s = 0; s < m.num_states(); ++s)
      CHECK(std::abs(r.values[s] - expect[s]) <= r.outcome.error_bound + 1e-10);
  }
}

TEST_CASE("a random initial policy (Algorithm 1) reaches the same optimum") {
  const Model m = ref::random_model(6, {2, 3}, {2, 3}, 2, 0.9, 21);
  const std::vector<double> expect = ref::augmented_optimum(m);
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    SolveOptions o;
    o.limits.tolerance = 1e-10;
    o.initial_policy_seed = seed;
    const SolveResult r = solve_ap_pi(m, o);
    CHECK(r.outcome.converged());
    for (std::uint32_t s = 0; s < m.num_states(); ++s) CHECK(std::abs(r.values[s] - expect[s]) <= r.outcome.error_bound + 1e-11);
  }
}

TEST_CASE("a tolerance below double precision ends with precision_limit, not a hang") {
  const Model m = ref::random_model(8, {2, 2}, {2, 3}, 3, 0.99, 7);
  for (const auto& cfg : ref::all_configs()) {
    CAPTURE(cfg.name);
    SolveOptions o;
    o.evaluation = cfg.evaluation;
    o.limits.tolerance = 1e-15;
    const SolveResult r = cfg.value_iteration ? solve_ap_vi(m, o) : solve_ap_pi(m, o);
    CHECK_FALSE(r.outcome.converged());
    CHECK(r.outcome.status == Status::precision_limit);
    CHECK(r.outcome.error_bound < 1e-9);
    CHECK(r.outcome.sweeps < 10000);
  }
}
