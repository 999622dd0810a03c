// The baselines under state-dependent choices (contract, rule "next": null; docs/algorithms.md,
// "State-dependent choices"): the exact ones (augmented, augmented-history, and exhaustive on
// deterministic models) reach AP-PI's optimum and the mask-aware reference's
// (ref::augmented_optimum, value iteration by digits); naive and stationary stay below it, and
// every baseline's objective is the value of the policy it returns, recomputed on the
// reference chain (ref::chain_values: the rule executed by digits, a dense solve). Also the
// stationary search's caps: a small one is reported as such, with the reached policy's value.
#include <cmath>

#include <doctest/doctest.h>

#include "apsolve/baselines.hpp"
#include "apsolve/request.hpp"
#include "apsolve/solvers.hpp"
#include "reference.hpp"

using namespace apsolve;

namespace {

// Masked random models: one factor (every unavailable held value releases), coprime and
// nested persistences, deterministic (succ = 1) and stochastic ones.
const std::vector<ref::MaskedShape> kShapes{
    {5, {3}, {3}, 2, 0.9, 0.5},    {6, {2, 2}, {2, 3}, 2, 0.95, 0.4}, {5, {3, 2}, {2, 4}, 3, 0.9, 0.6},
    {4, {2, 2, 2}, {1, 2, 4}, 2, 0.8, 0.3}, {6, {2, 2}, {2, 3}, 1, 0.9, 0.5}, {5, {3, 2}, {1, 2}, 1, 0.85, 0.6},
};

double ap_pi_objective(const Model& m) {
  SolveOptions o;
  o.limits.tolerance = 1e-10;
  const SolveResult r = solve_ap_pi(m, o);
  REQUIRE(r.outcome.converged());
  return r.objective;
}

// The returned policy follows the rule (by digits, not the library's schedule), and its value
// on the reference chain is the reported objective.
void check_policy(const Model& m, const BaselineResult& r) {
  CAPTURE(r.method);
  const ref::Digits d(m);
  for (std::uint32_t t = 0; t < d.L; ++t)
    for (std::uint32_t s = 0; s < m.num_states(); ++s)
      for (std::uint32_t prev = 0; prev < d.A; ++prev) {
        const std::uint32_t a = ref::proposal(r.policy, d, t, s, prev);
        CHECK(d.is_available(s, a));
        if (d.keeps(t, s, prev)) CHECK(d.project(t, prev, a) == a);
      }
  const auto chain = ref::chain_values(m, d, d.L, ref::deterministic_rule(r.policy, d));
  REQUIRE(chain);
  double value = 0;
  for (std::uint32_t s = 0; s < m.num_states(); ++s) value += m.initial[s] * chain->at(0, s, 0);
  const double own = r.policy_exact ? r.objective : r.extra["policy_objective"].get<double>();
  CHECK(std::abs(own - value) <= 1e-8 * (1 + std::abs(value)) + chain->error);
}

BaselineOptions tight() {
  BaselineOptions o;
  o.limits.tolerance = 1e-10;
  return o;
}

}  // namespace

TEST_CASE("masked baselines: augmented and augmented-history reach AP-PI's and the reference's optimum") {
  std::uint64_t seed = 700;
  for (const ref::MaskedShape& sh : kShapes) {
    for (int rep = 0; rep < 2; ++rep, seed += 2) {
      const Model m = ref::masked_random_model(sh, seed);
      CAPTURE(seed);
      const double opt = ref::dot_initial(m, ref::augmented_optimum(m)), pi = ap_pi_objective(m);
      CHECK(std::abs(pi - opt) <= 1e-8 * (1 + std::abs(opt)));
      for (const char* name : {"augmented", "augmented-history"}) {
        CAPTURE(name);
        const BaselineResult r = solve_baseline(name, m, tight());
        REQUIRE(r.outcome.converged());
        CHECK(std::abs(r.objective - pi) <= 1e-8 * (1 + std::abs(pi)));
        CHECK(std::abs(r.extra["augmented_objective"].get<double>() - opt) <= 1e-8 * (1 + std::abs(opt)));
        check_policy(m, r);
      }
    }
  }
}

TEST_CASE("masked baselines: exhaustive is exact on deterministic models, open-loop below on stochastic ones") {
  std::uint64_t seed = 800;
  for (const ref::MaskedShape& sh : kShapes) {
    for (int rep = 0; rep < 2; ++rep, seed += 2) {
      const Model m = ref::masked_random_model(sh, seed);
      CAPTURE(seed);
      const double opt = ref::dot_initial(m, ref::augmented_optimum(m));
      const BaselineResult r = solve_exhaustive(m, tight());
      REQUIRE(r.outcome.converged());
      if (sh.succ == 1) {  // one successor: the best open-loop sequence is the closed-loop optimum
        CHECK(r.policy_exact);
        CHECK(std::abs(r.objective - ap_pi_objective(m)) <= 1e-8 * (1 + std::abs(opt)));
        CHECK(std::abs(r.objective - opt) <= 1e-8 * (1 + std::abs(opt)));
      } else {
        CHECK(r.objective <= opt + 1e-8 * (1 + std::abs(opt)));
      }
      check_policy(m, r);
    }
  }
}

TEST_CASE("masked baselines: naive and stationary stay below the optimum and report their policy's value") {
  std::uint64_t seed = 900;
  for (const ref::MaskedShape& sh : kShapes) {
    for (int rep = 0; rep < 2; ++rep, seed += 2) {
      const Model m = ref::masked_random_model(sh, seed);
      CAPTURE(seed);
      const double opt = ref::dot_initial(m, ref::augmented_optimum(m));
      BaselineOptions enumerate = tight(), ascend = tight();
      ascend.enumeration_limit = 0;  // coordinate ascent even where enumeration would do
      const BaselineResult n = solve_naive(m, tight()), e = solve_stationary(m, enumerate),
                           a = solve_stationary(m, ascend);
      CHECK(a.extra["search"] == "coordinate ascent");
      for (const BaselineResult* r : {&n, &e, &a}) {
        CAPTURE(r->method);
        REQUIRE(r->outcome.converged());
        CHECK(r->objective <= opt + 1e-8 * (1 + std::abs(opt)));
        check_policy(m, *r);
      }
      for (const BaselineResult* r : {&e, &a})  // pi(s) is one of s's available actions
        for (std::uint32_t s = 0; s < m.num_states(); ++s)
          CHECK(m.is_available(m.row(s, r->extra["stationary_policy"][s].get<std::uint32_t>())));
      if (e.extra["search"] == "enumeration") {  // the best stationary policy: the ascent cannot beat it
        CHECK(a.objective <= e.objective + 1e-8 * (1 + std::abs(e.objective)));
        CHECK(a.objective >= n.objective - 1e-8 * (1 + std::abs(n.objective)));
      }
    }
  }
}

TEST_CASE("masked baselines: the released hold of the hand-built model in every baseline") {
  // s0: x=0 stays (reward 0), x=1 goes to s1 (reward 1); s1 offers only x=0. c = 2: at phase 1
  // in s1 the held x=1 is released. Optimum V(s0) = 1 / (1 - 0.81) (docs: test_state_dependent_choices).
  Model m;
  m.name = "release";
  m.discount = 0.9;
  m.states = index_names(2);
  m.factors = {{"x", index_names(2), 2}};
  m.rebuild_schedule();
  TransitionBuilder b;
  b.add_entry(0, 1.0), b.end_row(), b.add_entry(1, 1.0), b.end_row(), b.end_state();
  b.add_entry(0, 1.0), b.end_row(), b.end_row(), b.end_state();
  m.available = {true, true, true, false};
  m.transitions = b.finish(m.available);
  m.reward = {0.0, 1.0, 0.0, 0.0};
  m.initial = {1.0, 0.0};
  m.check_consistency();
  for (const std::string& name : baseline_names()) {
    CAPTURE(name);
    const BaselineResult r = solve_baseline(name, m, tight());
    REQUIRE(r.outcome.converged());
    CHECK(r.objective == doctest::Approx(1.0 / 0.19).epsilon(1e-9));  // every method finds it here
    check_policy(m, r);
  }
}

TEST_CASE("stationary: a small cap stops the search and says so, with the reached policy's exact value") {
  for (const bool mask : {false, true}) {
    CAPTURE(mask);
    Model m = ref::random_model(12, {2, 2}, {2, 3}, 3, 0.9, 31);
    if (mask) m = ref::with_random_mask(std::move(m), 0.4, 32);
    BaselineOptions o = tight();
    o.limits.max_iterations = 3;  // evaluations: the naive start and two moves at most
    const BaselineResult r = solve_stationary(m, o);
    CHECK(r.extra["search"] == "coordinate ascent");
    CHECK(r.outcome.status == Status::iteration_limit);
    CHECK_FALSE(r.outcome.converged());
    CHECK(r.extra["evaluations"].get<std::uint64_t>() == 3);
    check_policy(m, r);
    // Uncapped, the same search finishes and is at least as good.
    const BaselineResult full = solve_stationary(m, tight());
    REQUIRE(full.outcome.converged());
    CHECK(full.objective >= r.objective - 1e-9);
    CHECK(full.extra["evaluations"].get<std::uint64_t>() > 3);
  }
}

TEST_CASE("stationary: without a cap of the user's, the default work cap stops the search and says so") {
  const Model m = ref::with_random_mask(ref::random_model(12, {2, 2}, {2, 3}, 3, 0.9, 41), 0.3, 42);
  BaselineOptions o = tight();
  o.search_entries = 20'000;  // a few evaluations' sweeps
  const BaselineResult r = solve_stationary(m, o);
  CHECK(r.outcome.status == Status::sweep_limit);
  CHECK_FALSE(r.outcome.converged());
  CHECK(r.extra["search_cap"]["reached"].get<bool>());
  const std::uint64_t cap = r.extra["search_cap"]["sweeps"].get<std::uint64_t>();
  CHECK(r.extra["search_sweeps"].get<std::uint64_t>() <= cap);
  check_policy(m, r);  // the policy it reached, with its exact value
  // The user's cap replaces the default one; the default one, raised, lets the search finish.
  o.limits.max_iterations = 1'000'000;
  const BaselineResult user = solve_stationary(m, o);
  CHECK_FALSE(user.extra.contains("search_cap"));
  CHECK(user.outcome.converged());
  o.limits.max_iterations.reset();
  o.search_entries = 1'000'000'000'000;
  const BaselineResult raised = solve_stationary(m, o);
  CHECK(raised.outcome.converged());
  CHECK_FALSE(raised.extra["search_cap"]["reached"].get<bool>());
  CHECK(raised.objective == doctest::Approx(user.objective).epsilon(1e-12));
}

TEST_CASE("masked baselines: --compare's front door runs every method on a masked model") {
  const Model m = ref::masked_random_model(kShapes[1], 77);
  Request request;
  request.limits.tolerance = 1e-10;
  const Comparison c = compare(m, request, "masked.json", {});
  REQUIRE(c.rows.size() == 1 + baseline_names().size());
  const double pi = c.rows[0].objective;
  for (const CompareRow& row : c.rows) {
    CAPTURE(row.method);
    CHECK(row.skipped.empty());
    CHECK(row.converged);
    CHECK(row.objective <= pi + 1e-8 * (1 + std::abs(pi)));
    if (row.method == "augmented" || row.method == "augmented-history")
      CHECK(std::abs(row.objective - pi) <= 1e-8 * (1 + std::abs(pi)));
  }
}
