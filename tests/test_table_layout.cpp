// TableLayout: the shapes and offsets of the phase tables on schedules with several free masks,
// the one check of tables and policies and its messages, and the direct and Krylov solves that
// write the contiguous tables in place.
#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>

#include "apsolve/generators.hpp"
#include "apsolve/operators.hpp"
#include "apsolve/solvers.hpp"
#include "apsolve/table_layout.hpp"
#include "reference.hpp"

using namespace apsolve;

namespace {
// sizes (2, 3, 2), persistence (1, 2, 3): L = 6 and four free masks. X_t = |A| / F_t with
// F_0 = 12 (all free), F_1 = F_5 = 2 (factor 0), F_2 = F_4 = 6 (factors 0, 1), F_3 = 4 (0, 2).
Model three_masks() { return ref::random_model(5, {2, 3, 2}, {1, 2, 3}, 2, 0.9, 4); }
}  // namespace

TEST_CASE("table layout: X_t and the offsets of the phase tables, with and without ghost columns") {
  const Model m = three_masks();
  const TableLayout layout(m.schedule, 5);
  REQUIRE(layout.period() == 6);
  const std::vector<std::uint32_t> X{1, 6, 2, 3, 2, 6};
  const std::vector<std::uint64_t> offset{0, 5, 35, 45, 60, 70};
  for (std::uint32_t t = 0; t < 6; ++t) {
    CHECK(layout.fixed_count(t) == X[t]);
    CHECK(layout.offset(t) == offset[t]);
    CHECK(layout.table_size(t) == 5 * X[t]);
    CHECK(layout.policy_size(t) == 5 * X[t]);
  }
  CHECK(layout.entries() == 100);
  CHECK(layout.columns() == 5);

  const TableLayout ghosts(m.schedule, 5, 7);  // a rank's 5 owned states and 2 ghosts
  CHECK(ghosts.columns() == 7);
  CHECK(ghosts.entries() == 140);
  CHECK(ghosts.offset(3) == 63);
  CHECK(ghosts.table_size(1) == 42);
  CHECK(ghosts.policy_size(1) == 30);  // policies hold owned states only
  CHECK_THROWS_WITH_AS(TableLayout(m.schedule, 5, 4), "4 table columns for 5 states", std::invalid_argument);

  // The tables are one array: W[t] views [offset(t), offset(t + 1)) of flat().
  ValueTables W = ghosts.zero_tables();
  REQUIRE(W.size() == 6);
  CHECK(W.flat().size() == 140);
  for (std::uint32_t t = 0; t < 6; ++t) {
    CHECK(W.offset(t) == ghosts.offset(t));
    CHECK(W[t].size() == 7 * X[t]);
    CHECK(W[t].data() == W.flat().data() + ghosts.offset(t));
  }
  W[3][2] = 4.5;
  CHECK(W.flat()[65] == 4.5);
  for (double v : W[2]) CHECK(v == 0.0);
}

TEST_CASE("table layout: the initial policy keeps the fixed part with free factors 0, the random one keeps it") {
  const Model m = three_masks();
  const Schedule& sc = m.schedule;
  const TableLayout layout(sc, 5);
  const PeriodicPolicy pi0 = layout.initial_policy();
  REQUIRE(pi0.period() == 6);
  for (std::uint32_t t = 0; t < 6; ++t) {
    REQUIRE(pi0.actions[t].size() == layout.policy_size(t));
    for (std::uint64_t i = 0; i < pi0.actions[t].size(); ++i)
      CHECK(pi0.actions[t][i] == sc.compose(t, std::uint32_t(i % layout.fixed_count(t)), 0));
  }
  // Phase 1 frees factor 0 only: entry x = 4 of state 2 keeps factors 1 and 2 as x's digits
  // (x = 4 is (2, 0)), so its action is 0 * 6 + 2 * 2 + 0 = 4.
  CHECK(pi0.actions[1][2 * 6 + 4] == 4);

  const PeriodicPolicy r = layout.random_policy(11);
  layout.check(r);
  CHECK(r.actions == layout.random_policy(11).actions);
  CHECK(r.actions != pi0.actions);
  for (std::uint32_t t = 0; t < 6; ++t)
    for (std::uint64_t i = 0; i < r.actions[t].size(); ++i)
      CHECK(sc.fixed_part(t, r.actions[t][i]) == i % layout.fixed_count(t));
}

TEST_CASE("table layout: one check, and the message names the first mismatch") {
  const Model m = three_masks();
  const TableLayout layout(m.schedule, 5);
  const Model flat = ref::random_model(5, {2, 3}, {1, 1}, 2, 0.9, 1);  // L = 1
  using E = std::invalid_argument;

  CHECK_THROWS_WITH_AS(layout.check(TableLayout(flat.schedule, 5).zero_tables()),
                       "the value tables have 1 phases, the period is 6", E);
  CHECK_THROWS_WITH_AS(layout.check(TableLayout(m.schedule, 5, 7).zero_tables()),
                       "value table 0 has 7 entries, expected 5 (5 columns x 1 fixed parts)", E);
  CHECK_THROWS_WITH_AS(layout.check(ValueTables{}), "the value tables have 0 phases, the period is 6", E);
  layout.check(layout.zero_tables());

  const PeriodicPolicy good = layout.initial_policy();
  PeriodicPolicy pi = good;
  pi.actions.pop_back();
  CHECK_THROWS_WITH_AS(layout.check(pi), "the policy has 5 phases, the period is 6", E);
  pi = good;
  pi.actions[2].pop_back();
  CHECK_THROWS_WITH_AS(layout.check(pi), "phase 2 has 9 entries, expected 10", E);
  pi = good;
  pi.actions[1][3] = 12;
  CHECK_THROWS_WITH_AS(layout.check(pi), "phase 1 entry 3 is action 12, out of range", E);
  layout.check(pi, false);  // the sizes alone pass
  pi = good;
  pi.actions[1][0] = m.schedule.compose(1, 1, 0);  // fixed part 1 stored under x = 0
  CHECK_THROWS_WITH_AS(layout.check(pi), "phase 1 entry 0 changes a factor that is not free at that phase", E);

  // The operators' phase calls run the same check on the tables they read and write.
  const PhaseOperators ops(m, 1);
  ValueTables wrong = TableLayout(m.schedule, 5, 7).zero_tables();
  CHECK_THROWS_WITH_AS(ops.evaluate_phase(0, good, wrong), "value table 0 has 7 entries, expected 5 (5 columns x 1 fixed parts)", E);
  ValueTables W = ops.layout().zero_tables();
  pi = good;
  pi.actions[4].resize(3);
  CHECK_THROWS_WITH_AS(ops.evaluate_phase(4, pi, W), "phase 4 has 3 entries, expected 10", E);
  CHECK_THROWS_WITH_AS(evaluate_in_place(ops, pi, W, Evaluation::direct, 1e-9, 10, nullptr),
                       "phase 4 has 3 entries, expected 10", E);
}

TEST_CASE("direct and Krylov evaluations solve into the tables' own storage") {
  // Figure 1's optimal policy: V(s0) = gamma^6 / (1 - gamma) (docs/figure1.md).
  const Model f = make_figure1();
  SolveOptions o;
  o.limits.tolerance = 1e-10;
  const SolveResult best = solve_ap_pi(f, o);
  const PhaseOperators fops(f, 1);
  ValueTables V = fops.layout().zero_tables();
  // No sweeps (budget 0): the tables hold the linear solve's answer alone.
  const EvaluationStep none = evaluate_in_place(fops, best.policy, V, Evaluation::direct, 1e-10, 0, nullptr);
  CHECK(none.sweeps == 0);
  CHECK(V[0][0] == doctest::Approx(std::pow(0.95, 6) / 0.05).epsilon(1e-12));
  CHECK(V[0][3] == doctest::Approx(20.0).epsilon(1e-12));

  const Model m = three_masks();
  const PhaseOperators ops(m, 1);
  const PeriodicPolicy pi = ops.layout().random_policy(3);
  EvaluationOptions tight;
  tight.limits.tolerance = 1e-12;
  tight.evaluation = Evaluation::sweeps;
  const EvaluationResult exact = evaluate_policy(ops, pi, tight);
  REQUIRE(exact.outcome.converged());
  for (Evaluation e : {Evaluation::direct, Evaluation::krylov}) {
    ValueTables W = ops.layout().zero_tables();
    const double* storage = W.flat().data();
    evaluate_in_place(ops, pi, W, e, 1e-9, 0, nullptr);
    CHECK(W.flat().data() == storage);
    const double allowed = e == Evaluation::direct ? 1e-10 : 1e-7;
    for (std::uint64_t i = 0; i < W.flat().size(); ++i) CHECK(std::abs(W.flat()[i] - exact.tables.flat()[i]) <= allowed);
    // And with the certifying sweeps after it, the evaluation ends converged at its bound.
    const EvaluationStep step = evaluate_in_place(ops, pi, W, e, 1e-10, 1000, nullptr);
    CHECK(step.status == Status::converged);
    CHECK(step.bound <= 1e-10);
  }

  // Tables with ghost columns (a distributed rank's) are not the system's unknowns: refused.
  const PhaseOperators rank(m, 1, 7);
  ValueTables G = rank.layout().zero_tables();
  CHECK_THROWS_WITH_AS(evaluate_in_place(rank, pi, G, Evaluation::direct, 1e-9, 0, nullptr),
                       "the L-cyclic system needs tables of 5 states, not 7 columns", std::invalid_argument);
}
