// Default solves finish (docs/algorithms.md, "Stopping rules and caps"): with no cap given, the
// caps follow from the tolerance and gamma^L, so AP-PI (every evaluation) and AP-VI end
// converged even at discounts near 1; an explicit cap is never overridden.
#include <doctest/doctest.h>

#include <cmath>

#include "apsolve/solvers.hpp"
#include "reference.hpp"
#include "solver_configs.hpp"

using namespace apsolve;

namespace {

SolveResult solve_default(const ref::SolverConfig& cfg, const Model& m, double tolerance) {
  SolveOptions o;  // every cap at its default
  o.limits.tolerance = tolerance;
  o.evaluation = cfg.evaluation;
  return cfg.value_iteration ? solve_ap_vi(m, o) : solve_ap_pi(m, o);
}

void check_against_reference(const Model& m, const SolveResult& r) {
  const std::vector<double> expect = ref::augmented_optimum(m);
  for (std::uint32_t s = 0; s < m.num_states(); ++s) {
    CAPTURE(s);
    CHECK(std::abs(r.values[s] - expect[s]) <= r.outcome.error_bound + 1e-11 * (1 + std::abs(expect[s])));
  }
}

}  // namespace

TEST_CASE("default caps: every solver converges at discounts 0.99 and 0.999 without a cap") {
  for (double gamma : {0.99, 0.999}) {
    const Model m = ref::random_model(50, {2, 2}, {1, 2}, 3, gamma, 11);
    for (const auto& cfg : ref::all_configs()) {
      CAPTURE(gamma);
      CAPTURE(cfg.name);
      const SolveResult r = solve_default(cfg, m, 1e-8);
      CHECK(r.outcome.status == Status::converged);
      CHECK(r.outcome.converged());
      CHECK(r.outcome.error_bound <= 1e-8);
      // The caps were not what ended the solve, and they are the documented defaults.
      CHECK(r.caps.iterations == default_caps(m, 1e-8).iterations);
      CHECK(r.outcome.iterations < r.caps.iterations);
      check_against_reference(m, r);
    }
  }
}

TEST_CASE("default caps: discount 0.9999 converges where double precision can certify the tolerance") {
  const Model m = ref::random_model(50, {2, 2}, {1, 2}, 3, 0.9999, 12);
  for (const auto& cfg : ref::all_configs()) {
    CAPTURE(cfg.name);
    // Values near 1e4: 1e-6 is certifiable, and 1e-8 is below the rounding allowance, which
    // must end at precision_limit (never at a cap) with the bound still honest.
    const SolveResult r = solve_default(cfg, m, 1e-6);
    CHECK(r.outcome.status == Status::converged);
    CHECK(r.outcome.error_bound <= 1e-6);
    check_against_reference(m, r);
    const SolveResult fine = solve_default(cfg, m, 1e-8);
    CHECK((fine.outcome.status == Status::converged || fine.outcome.status == Status::precision_limit));
    CHECK(fine.outcome.iterations < fine.caps.iterations);
    check_against_reference(m, fine);
  }
}

TEST_CASE("default caps: an explicit cap is never overridden") {
  const Model m = ref::random_model(50, {2, 2}, {1, 2}, 3, 0.99, 13);
  for (const auto& cfg : ref::all_configs()) {
    CAPTURE(cfg.name);
    SolveOptions o;
    o.evaluation = cfg.evaluation;
    o.limits.max_iterations = 2;
    const SolveResult r = cfg.value_iteration ? solve_ap_vi(m, o) : solve_ap_pi(m, o);
    CHECK(r.outcome.status == Status::iteration_limit);
    CHECK_FALSE(r.outcome.converged());
    CHECK(r.outcome.iterations == 2);
    CHECK(r.caps.iterations == 2);
  }
}

TEST_CASE("default caps: the iteration count follows gamma^L and the tolerance") {
  // Worst case of value iteration from zero with R = 1: (1+g) g^k / ((1-gamma)(1-g)) <= tol.
  const double gamma = 0.99, tol = 1e-8;
  const double g = gamma * gamma;
  const double k = std::log(tol * (1 - gamma) * (1 - g) / (1 + g)) / std::log(g);
  const std::uint64_t n = cycles_to_certify(gamma, 2, 1.0, tol);
  CHECK(double(n) >= k);
  CHECK(double(n) <= 1.25 * k + 17);
  // Longer periods contract more per cycle, so they need fewer cycles.
  CHECK(cycles_to_certify(gamma, 6, 1.0, tol) < n);
  // Nothing to certify: the minimum.
  CHECK(cycles_to_certify(0.0, 1, 1.0, tol) == 100);
  CHECK(cycles_to_certify(0.9, 1, 0.0, tol) == 100);
}
