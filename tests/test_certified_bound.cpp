// certified_bound and centre_tables (docs/algorithms.md, "Stopping rules and certified
// bounds"): the span of a cycle's change, centred, bounds the error of every table; checked
// by arithmetic, and against the reference's chain values after every cycle of a sweep.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "apsolve/operators.hpp"
#include "apsolve/solvers.hpp"
#include "apsolve/table_layout.hpp"
#include "reference.hpp"

using namespace apsolve;

TEST_CASE("certified bound: the half-width of the change, centred on its middle") {
  const CycleBound b = certified_bound(0.5, ChangeRange{0.2, 0.4}, 1e-12);
  CHECK(b.centre == doctest::Approx(0.6).epsilon(1e-15));        // 0.3 / (1 - 0.5)
  CHECK(b.bound == doctest::Approx(0.1 + 1e-12).epsilon(1e-15));  // 0.5 * 0.1 / 0.5
  CHECK(b.table_bound == doctest::Approx(0.2 + 1e-12).epsilon(1e-15));
  CHECK_FALSE(b.precision_limit);
  // A constant change certifies exactly: only rounding is left.
  const CycleBound c = certified_bound(0.9, ChangeRange{3.0, 3.0}, 1e-12);
  CHECK(c.bound == 1e-12);
  CHECK(c.precision_limit);
  CHECK(c.centre == doctest::Approx(30.0).epsilon(1e-14));
  // Nothing written (no states): no error beyond rounding, nothing to move.
  const CycleBound e = certified_bound(0.9, ChangeRange{}, 1e-12);
  CHECK(e.bound == 1e-12);
  CHECK(e.centre == 0.0);
}

TEST_CASE("certified bound: never looser than the residual bound, and finite arithmetic at the extremes") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  for (int i = 0; i < 1000; ++i) {
    double lo = u(rng), hi = u(rng);
    if (lo > hi) std::swap(lo, hi);
    const ChangeRange d{lo, hi};
    const double g = 0.99;
    const CycleBound b = certified_bound(g, d, 0.0);
    CHECK(b.bound <= g * d.residual() / (1 - g) * (1 + 1e-15));
    CHECK(b.table_bound <= d.residual() / (1 - g) * (1 + 1e-15));
  }
  // high - low overflows: halves are taken first.
  const CycleBound wide = certified_bound(0.0, ChangeRange{-1e308, 1e308}, 0.0);
  CHECK(wide.table_bound == 1e308);
  CHECK(wide.centre == 0.0);
  // The middle over 1 - gamma^L overflows: no centring, the residual bound instead.
  const CycleBound far = certified_bound(0.9, ChangeRange{1e308, 1e308}, 0.0);
  CHECK(far.centre == 0.0);
  CHECK(std::isinf(far.table_bound));
  CHECK_FALSE(std::isnan(far.bound));
}

TEST_CASE("centre_tables: W_t moves by gamma^(L-t) of the centre, W_0 by gamma^L") {
  // sizes (2, 3) with persistence (1, 3): L = 3, X = {1, 2, 2} fixed parts per state.
  const Schedule schedule({2, 3}, {1, 3});
  const TableLayout layout(schedule, 2);
  ValueTables W = layout.zero_tables();
  REQUIRE(W.size() == 3);
  W[0][1] = 1.0;
  W[2][3] = 5.0;
  centre_tables(W, 0.5, 8.0);
  for (std::uint32_t t = 0; t < 3; ++t)
    for (std::uint64_t i = 0; i < W[t].size(); ++i) {
      CAPTURE(t);
      CAPTURE(i);
      const double before = t == 0 && i == 1 ? 1.0 : t == 2 && i == 3 ? 5.0 : 0.0;
      const double shift = t == 2 ? 4.0 : t == 1 ? 2.0 : 1.0;  // 0.5 * 8, 0.25 * 8, 0.125 * 8
      CHECK(W[t][i] == before + shift);
    }
  ValueTables Z = layout.zero_tables();
  centre_tables(Z, 0.0, 1e300);  // gamma = 0: W_0 is exact after one cycle, nothing moves
  for (std::uint32_t t = 0; t < 3; ++t)
    for (double v : Z[t]) CHECK(v == 0.0);
}

// After every cycle of an evaluation from zero, each centred table is within table_bound of
// the policy's exact values (W_0 within bound), on a well-mixing and a non-mixing model.
TEST_CASE("certified bound: sound after every cycle, against the reference's chain values") {
  struct Case { const char* name; Model m; };
  Case cases[] = {{"random, 4 successors", ref::random_model(12, {2, 3}, {1, 2}, 4, 0.95, 3)},
                  {"deterministic (closed cycles)", ref::random_model(12, {2, 2}, {2, 3}, 1, 0.9, 4)}};
  for (const Case& k : cases) {
    CAPTURE(k.name);
    const Model& m = k.m;
    const ref::Digits d(m);
    std::mt19937_64 rng(9);
    const PeriodicPolicy pi = ref::random_policy(m, d, rng);
    const auto exact = ref::chain_values(m, d, m.period(), ref::deterministic_rule(pi, d));
    REQUIRE(exact);
    const PhaseOperators ops(m, 1);
    ValueTables W = ops.layout().zero_tables();
    for (std::uint64_t cycle = 1; cycle <= 30; ++cycle) {
      CAPTURE(cycle);
      const EvaluationStep st = evaluate_in_place(ops, pi, W, Evaluation::sweeps, 0.0, 1, nullptr);
      const double slack = 1e-12 + exact->error;
      for (std::uint32_t s = 0; s < m.num_states(); ++s) {
        CHECK(std::abs(W[0][s] - exact->at(0, s, 0)) <= st.bound + slack);
        for (std::uint32_t t = 1; t < m.period(); ++t)
          for (std::uint32_t prev = 0; prev < d.A; ++prev)
            CHECK(std::abs(W[t][s * d.fixed_count(t) + d.fixed_index(t, prev)] - exact->at(t, s, prev)) <=
                  st.table_bound + slack);
      }
    }
  }
}

TEST_CASE("certified bound: the span certifies a well-mixing chain in a few cycles, a non-mixing one at gamma^L") {
  // gamma = 0.99, L = 1: the residual bound needs ln(1e-8 (1 - g) / R) / ln g, some 2,300
  // cycles from zero; the span of a random chain's change contracts with its mixing.
  const Model mixing = ref::random_model(200, {4}, {1}, 6, 0.99, 2);
  const EvaluationResult fast = evaluate_policy(mixing, TableLayout(mixing.schedule, mixing.num_states()).initial_policy(),
                                                [] { EvaluationOptions o; o.evaluation = Evaluation::sweeps; return o; }());
  CHECK(fast.outcome.converged());
  CHECK(fast.outcome.sweeps < 60);
  // Closed cycles (one successor per pair): the constant mode is not the slow one, so the
  // span shrinks only as gamma and the sweeps take the residual bound's count.
  const Model cycles = ref::random_model(200, {4}, {1}, 1, 0.99, 2);
  const EvaluationResult slow = evaluate_policy(cycles, TableLayout(cycles.schedule, cycles.num_states()).initial_policy(),
                                                [] { EvaluationOptions o; o.evaluation = Evaluation::sweeps; return o; }());
  CHECK(slow.outcome.converged());
  CHECK(slow.outcome.sweeps > 1000);
}

TEST_CASE("evaluation choice: a provisional Krylov choice keeps the sweeps where they contract fast") {
  // gamma = 0.95, L = 1, 8 actions, 5 successors: the rule says Krylov, the probe keeps sweeping,
  // so the default solve is the sweeps' solve, bit for bit.
  const Model m = ref::random_model(200, {8}, {1}, 5, 0.95, 3);
  const EvaluationChoice c = choose_evaluation(m);
  REQUIRE(c.method == Evaluation::krylov);
  CHECK(c.probe);
  SolveOptions o;
  const SolveResult a = solve_ap_pi(m, o);
  o.evaluation = Evaluation::sweeps;
  const SolveResult s = solve_ap_pi(m, o);
  CHECK(a.outcome.sweeps == s.outcome.sweeps);
  CHECK(a.values == s.values);
  // Closed cycles: the sweeps measure gamma^L once the transient has passed, and hand over to
  // Krylov: far fewer cycles than the sweeps alone.
  const Model cyc = ref::random_model(200, {8}, {1}, 1, 0.95, 3);
  REQUIRE(choose_evaluation(cyc).probe);
  SolveOptions p;
  const SolveResult ac = solve_ap_pi(cyc, p);
  p.evaluation = Evaluation::sweeps;
  const SolveResult sc = solve_ap_pi(cyc, p);
  p.evaluation = Evaluation::krylov;
  const SolveResult kc = solve_ap_pi(cyc, p);
  CHECK(ac.outcome.converged());
  CHECK(ac.outcome.sweeps < sc.outcome.sweeps / 2);
  CHECK(kc.outcome.converged());
  for (std::uint32_t s = 0; s < cyc.num_states(); ++s)
    CHECK(std::abs(ac.values[s] - sc.values[s]) <= ac.outcome.error_bound + sc.outcome.error_bound);
}
