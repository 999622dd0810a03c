// The phase operators: Corollary 1 (Q_t = T_t Q_{t+1} at the fixed point), the factored
// improvement equals Eq. 8's plain O(|S||A|^2) maximisation, and Theorem 2 (monotone).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <thread>
#include <tuple>

#include "apsolve/operators.hpp"
#include "apsolve/solvers.hpp"
#include "reference.hpp"

using namespace apsolve;

TEST_CASE("Corollary 1: the evaluated tables satisfy W_t = select(T_t W_{t+1}) for every phase") {
  const Model m = ref::random_model(7, {2, 3}, {2, 3}, 3, 0.9, 3);
  PhaseOperators ops(m, 2);
  const PeriodicPolicy pi = TableLayout(m.schedule, m.num_states()).initial_policy();
  SolveOptions o;
  o.limits.tolerance = 1e-12;
  const EvaluationResult ev = evaluate_policy(m, pi, evaluation_options(o));
  REQUIRE(ev.outcome.converged());
  std::vector<double> Q;
  for (std::uint32_t t = 0; t < m.period(); ++t) {
    ops.q_table(t, ev.tables, Q);
    const std::uint32_t X = m.schedule.fixed_count(t);
    for (std::uint32_t s = 0; s < m.num_states(); ++s)
      for (std::uint32_t x = 0; x < X; ++x) {
        const std::uint32_t a = pi.actions[t][s * X + x];
        CHECK(ev.tables[t][s * X + x] == doctest::Approx(Q[s * m.num_actions() + a]).epsilon(1e-10));
      }
  }
}

TEST_CASE("the factored improvement equals the plain O(|S||A|^2) Eq. 8") {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const Model m = ref::random_model(6, {2, 3, 2}, {1, 2, 3}, 2, 0.9, seed);
    PhaseOperators ops(m, 2);
    const EvaluationResult ev = evaluate_policy(m, TableLayout(m.schedule, m.num_states()).initial_policy());
    PeriodicPolicy a = TableLayout(m.schedule, m.num_states()).initial_policy(), b = a;
    for (std::uint32_t t = 0; t < m.period(); ++t) {
      ops.improve_phase(t, ev.tables, a, 0.0, false);
      ops.improve_phase_plain(t, ev.tables, b);
      CHECK(a.actions[t] == b.actions[t]);
    }
    TableLayout(m.schedule, m.num_states()).check(a);
  }
}

TEST_CASE("Theorem 2: one improvement step never lowers any value") {
  const Model m = ref::random_model(8, {2, 2}, {2, 3}, 3, 0.95, 9);
  PhaseOperators ops(m, 2);
  SolveOptions o;
  o.limits.tolerance = 1e-12;
  o.evaluation = Evaluation::direct;
  PeriodicPolicy pi = TableLayout(m.schedule, m.num_states()).initial_policy();
  EvaluationResult before = evaluate_policy(m, pi, evaluation_options(o));
  for (int step = 0; step < 5; ++step) {
    for (std::uint32_t t = 0; t < m.period(); ++t) ops.improve_phase(t, before.tables, pi, 1e-12);
    const EvaluationResult after = evaluate_policy(m, pi, evaluation_options(o));
    for (std::uint32_t t = 0; t < m.period(); ++t)
      for (std::size_t i = 0; i < after.tables[t].size(); ++i)
        CHECK(after.tables[t][i] >= before.tables[t][i] - 1e-9);
    before = after;
  }
}

// The sweep over select_rows' contiguous copy is the same backup as over the model's rows:
// bit for bit (same kernel, same order), and equal to Eq. 5 written out from the CSR. The copy
// is made twice into the same rows, for two policies: the second reuses the first's arrays. The
// 700-state models are large enough for the copy and the sweeps to run on both threads.
TEST_CASE("evaluation over the selected rows equals the sweep over the model and Eq. 5") {
  for (const auto& [states, sizes, c] :
       {std::tuple{40u, std::vector<std::uint32_t>{2, 3}, std::vector<std::uint32_t>{1, 1}},
        std::tuple{40u, std::vector<std::uint32_t>{2, 3, 2}, std::vector<std::uint32_t>{1, 2, 3}},
        std::tuple{700u, std::vector<std::uint32_t>{2, 3, 2}, std::vector<std::uint32_t>{1, 2, 3}}}) {
    const Model m = ref::random_model(states, sizes, c, 4, 0.9, 7);
    CAPTURE(states);
    for (auto [threads, seed] : {std::pair{1u, 11u}, std::pair{2u, 11u}, std::pair{2u, 12u}}) {
      CAPTURE(threads);
      CAPTURE(seed);
      PhaseOperators ops(m, threads);
      const PeriodicPolicy pi = ops.layout().random_policy(seed);
      SelectedRows rows;
      REQUIRE(ops.select_rows(ops.layout().random_policy(seed + 100), rows, ~std::uint64_t{0}));
      REQUIRE(ops.select_rows(pi, rows, ~std::uint64_t{0}));
      ValueTables W = ops.layout().zero_tables();
      for (int i = 0; i < 2; ++i) ops.optimal_cycle(W);  // non-trivial tables
      ValueTables A = W, B = W;
      const ChangeRange ra = ops.evaluation_cycle(pi, A), rb = ops.evaluation_cycle(pi, B, &rows);
      CHECK(ra.low == rb.low);
      CHECK(ra.high == rb.high);
      CHECK(A == B);
      // Eq. 5 by hand, phases L-1 .. 0 (Gauss-Seidel): W_t[s,x] = R(s,a) + gamma sum P W_{t+1}[s', fixed_{t+1}(a)].
      ValueTables E = W;
      const TransitionMatrix& P = m.transitions;
      for (std::uint32_t t = m.period(); t-- > 0;) {
        const std::uint32_t u = (t + 1) % m.period(), X = m.schedule.fixed_count(t), Xu = m.schedule.fixed_count(u);
        const std::vector<double> next(E[u].begin(), E[u].end());
        for (std::uint32_t s = 0; s < m.num_states(); ++s)
          for (std::uint32_t x = 0; x < X; ++x) {
            const std::uint32_t a = pi.actions[t][s * X + x];
            const std::uint64_t r = m.row(s, a);
            double acc = 0;
            for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j)
              acc += P.value()[j] * next[std::uint64_t{P.column()[j]} * Xu + m.schedule.fixed_part(u, a)];
            E[t][s * X + x] = m.reward[r] + m.discount * acc;
          }
      }
      for (std::uint32_t t = 0; t < m.period(); ++t)
        for (std::size_t i = 0; i < E[t].size(); ++i) CHECK(B[t][i] == doctest::Approx(E[t][i]).epsilon(1e-13));
    }
  }
}

// The evaluation copies the policy's rows only where the predicted cycles repay it
// (SerialEngine's rule); copied or not, it must compute the same tables, bound and cycles: the
// same kernel over the same rows. A memory limit that leaves no room beside the model and the
// tables forces the sweeps over the model's rows; a tight tolerance predicts enough cycles for
// the copy. Random and masked models (a masked state's rows are shorter or empty), on the
// parallel path (over 32768 entries) and on one thread.
TEST_CASE("an evaluation gives the same tables whether it copies the policy's rows or sweeps them in place") {
  const Model plain = ref::random_model(3000, {2, 3}, {1, 2}, 4, 0.95, 21);
  const Model masked = ref::with_random_mask(plain, 0.4, 22);
  for (const Model* m : {&plain, &masked}) {
    CAPTURE(m->has_mask());
    REQUIRE(m->transitions.nnz() > 32768);
    for (unsigned threads : {1u, 2u}) {
      CAPTURE(threads);
      PhaseOperators ops(*m, threads);
      PeriodicPolicy pi = ops.layout().random_policy(23);
      ops.layout().make_available(*m, pi);
      const EvaluationChoice sweeps{Evaluation::sweeps, "requested"};
      const std::uint64_t no_room = m->bytes() + value_table_bytes(*m);
      PhaseOperators::Workspace copied_ws = ops.workspace(), in_place_ws = ops.workspace();
      ValueTables copied = ops.layout().zero_tables(), in_place = copied;
      const EvaluationStep a = evaluate_in_place(ops, pi, copied, sweeps, 1e-11, 10000, nullptr, std::uint64_t{1} << 34, copied_ws);
      const EvaluationStep b = evaluate_in_place(ops, pi, in_place, sweeps, 1e-11, 10000, nullptr, no_room, in_place_ws);
      CHECK(copied_ws.work.row_copies == 1);
      CHECK(in_place_ws.work.row_copies == 0);
      CHECK(copied_ws.work.evaluation_entries == in_place_ws.work.evaluation_entries);
      CHECK(a.sweeps == b.sweeps);
      CHECK(a.status == b.status);
      CHECK(a.bound == doctest::Approx(b.bound).epsilon(1e-12));
      for (std::uint32_t t = 0; t < m->period(); ++t)
        for (std::size_t i = 0; i < copied[t].size(); ++i) CHECK(copied[t][i] == doctest::Approx(in_place[t][i]).epsilon(1e-12));
      // And both are the policy's values: the Bellman equation of Eq. 5 holds to the bound.
      ValueTables next = copied;
      ops.evaluation_cycle(pi, next);
      double worst = 0;
      for (std::size_t i = 0; i < next[0].size(); ++i) worst = std::max(worst, std::abs(next[0][i] - copied[0][i]));
      CHECK(worst <= 2 * a.table_bound + 1e-12);
    }
  }
}

// A sweep whose table is beyond the caches (at least 32 MiB) prefetches the gathers of the rows
// a few states ahead (src/solvers/operators.cpp, kGatherAhead): a hint only, so it must compute
// the tables of the sweep that does not. Tables of 4.2 * 10^6 columns (33.6 MB; the model's
// 3000 states read only the first 3000, as a distributed rank's ghost columns) take that path;
// the same operators over 3000 columns do not. Over the model's rows and over the copy, on the
// parallel path and on one thread; the last states (nothing ahead to prefetch) included.
TEST_CASE("an evaluation sweep prefetching its gathers computes the tables of one that does not") {
  const Model m = ref::random_model(3000, {5}, {1}, 20, 0.9, 31);
  REQUIRE(m.transitions.nnz() > 32768);
  const std::uint32_t wide = 4200000;
  for (unsigned threads : {1u, 2u}) {
    CAPTURE(threads);
    const PhaseOperators near(m, threads), far(m, threads, wide);
    REQUIRE(far.layout().table_size(0) * sizeof(double) >= (std::uint64_t{32} << 20));
    REQUIRE(near.layout().table_size(0) * sizeof(double) < (std::uint64_t{32} << 20));
    PhaseOperators::Workspace near_ws = near.workspace(), far_ws = far.workspace();
    const PeriodicPolicy pi = near.layout().random_policy(32);
    SelectedRows near_rows, far_rows;
    REQUIRE(near.select_rows(pi, near_rows, ~std::uint64_t{0}));
    REQUIRE(far.select_rows(pi, far_rows, ~std::uint64_t{0}));
    ValueTables a = near.layout().zero_tables(), b = far.layout().zero_tables();
    for (int cycle = 0; cycle < 6; ++cycle) {
      CAPTURE(cycle);
      const bool copy = cycle % 2 == 1;
      const ChangeRange ra = near.evaluation_cycle(pi, a, near_ws, copy ? &near_rows : nullptr);
      const ChangeRange rb = far.evaluation_cycle(pi, b, far_ws, copy ? &far_rows : nullptr);
      CHECK(ra.low == rb.low);
      CHECK(ra.high == rb.high);
      REQUIRE(std::equal(a[0].begin(), a[0].end(), b[0].begin()));
      CHECK(std::all_of(b[0].begin() + m.num_states(), b[0].end(), [](double v) { return v == 0.0; }));
    }
    CHECK(a[0][0] != 0.0);
  }
}

TEST_CASE("select_rows refuses a copy over its byte limit, and a copy of another layout is rejected") {
  const Model m = ref::random_model(30, {2, 2}, {1, 2}, 3, 0.9, 5);
  PhaseOperators ops(m, 1);
  const PeriodicPolicy pi = ops.layout().initial_policy();
  SelectedRows rows;
  CHECK_FALSE(ops.select_rows(pi, rows, 1000));
  CHECK(rows.phase.empty());
  REQUIRE(ops.select_rows(pi, rows, ~std::uint64_t{0}));
  const Model other = ref::random_model(31, {2, 2}, {1, 2}, 3, 0.9, 5);
  PhaseOperators ops2(other, 1);
  ValueTables W = ops2.layout().zero_tables();
  CHECK_THROWS_AS(ops2.evaluation_cycle(ops2.layout().initial_policy(), W, &rows), std::invalid_argument);
  // The evaluation still certifies when the copy does not fit beside the model and tables.
  const std::uint64_t tight = m.bytes() + value_table_bytes(m) + 100;
  ValueTables V = ops.layout().zero_tables();
  PhaseOperators::Workspace ws = ops.workspace();
  const EvaluationStep st = evaluate_in_place(ops, pi, V, EvaluationChoice{Evaluation::sweeps, "requested"}, 1e-8, 100000, nullptr, tight, ws);
  CHECK(st.status == Status::converged);
  CHECK(ws.selected.phase.empty());
}

TEST_CASE("two threads solving with one shared const PhaseOperators get the results of one") {
  // The sweeps' scratch is a per-solve Workspace, not operator state: solves sharing the
  // operators must not race. 2,000 states x 6 actions x 3 successors make the sweeps parallel
  // inside each solve too (nnz above the operators' threshold). L = 1 exercises the snapshot.
  for (const std::vector<std::uint32_t>& persistence : {std::vector<std::uint32_t>{2, 3}, std::vector<std::uint32_t>{1, 1}}) {
    const Model m = ref::random_model(2000, {2, 3}, persistence, 3, 0.9, 17);
    const PhaseOperators ops(m, 2);
    SolveOptions o;
    o.limits.tolerance = 1e-9;
    o.limits.threads = 2;
    const SolveResult pi_alone = solve_ap_pi(ops, o), vi_alone = solve_ap_vi(ops, o);
    REQUIRE(pi_alone.outcome.converged());
    REQUIRE(vi_alone.outcome.converged());
    constexpr int kRounds = 3;
    std::vector<SolveResult> a(kRounds), b(kRounds);
    std::thread ta([&] { for (auto& r : a) r = solve_ap_pi(ops, o); });
    std::thread tb([&] { for (auto& r : b) r = solve_ap_vi(ops, o); });
    ta.join();
    tb.join();
    for (int k = 0; k < kRounds; ++k) {
      CHECK(a[k].values == pi_alone.values);
      CHECK(a[k].policy.actions == pi_alone.policy.actions);
      CHECK(a[k].outcome.error_bound == pi_alone.outcome.error_bound);
      CHECK(b[k].values == vi_alone.values);
      CHECK(b[k].policy.actions == vi_alone.policy.actions);
      CHECK(b[k].outcome.iterations == vi_alone.outcome.iterations);
    }
  }
}
