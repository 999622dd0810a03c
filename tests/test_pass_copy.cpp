// The improvement pass's copy of the rows it chooses (Workspace::copy_choices): after every pass
// it is select_rows' copy of the new policy, bit for bit (one row layout, one copy routine),
// whether the pass wrote every row (the first copy, or groups whose rows differ in length,
// where thread ranges are moved together afterwards) or only the changed ones (an earlier copy,
// every group's rows of one length); and a solve whose evaluations sweep it is the solve that
// sweeps the model's rows.
#include <doctest/doctest.h>

#include <random>
#include <string>

#include "apsolve/operators.hpp"
#include "apsolve/solvers.hpp"
#include "reference.hpp"
#include "solvers/serial_engine.hpp"
#include "test_support.hpp"

using namespace apsolve;

namespace {

// `m` with row r cut to its first 1 + (r * 7 + s) % 4 entries, renormalised: the rows of a
// group differ in length, and so do the rows a policy chooses.
Model with_ragged_rows(Model m) {
  const TransitionMatrix& P = m.transitions;
  TransitionBuilder b;
  for (std::uint32_t s = 0; s < m.num_states(); ++s) {
    for (std::uint64_t r = P.group_start()[s]; r < P.group_start()[s + 1]; ++r) {
      const std::uint64_t j0 = P.row_start()[r], n = std::min<std::uint64_t>(P.row_length(r), 1 + (r * 7 + s) % 4);
      double total = 0;
      for (std::uint64_t j = j0; j < j0 + n; ++j) total += P.value()[j];
      std::vector<std::pair<std::uint32_t, double>> row;
      for (std::uint64_t j = j0; j < j0 + n; ++j) row.emplace_back(P.column()[j], P.value()[j] / total);
      b.add_row(row);
    }
    b.end_state();
  }
  m.transitions = b.finish(m.available);
  return m;
}

void require_same_rows(const SelectedRows& a, const SelectedRows& b) {
  REQUIRE(a.phase.size() == b.phase.size());
  for (std::size_t t = 0; t < a.phase.size(); ++t) {
    CAPTURE(t);
    const SelectedRows::Phase &x = a.phase[t], &y = b.phase[t];
    CHECK(x.rows.group_start() == y.rows.group_start());
    CHECK(x.rows.row_start() == y.rows.row_start());
    CHECK(x.rows.column() == y.rows.column());
    CHECK(x.rows.value() == y.rows.value());
    CHECK(x.reward == y.reward);
    CHECK(x.next_fixed == y.next_fixed);
    CHECK(x.actions == y.actions);
  }
}

struct Case {
  std::string name;
  Model model;
  bool uniform;  // every group's rows have one length
};

// nnz >= 2^15, so that 2 threads run the parallel pass.
std::vector<Case> cases() {
  std::vector<Case> all;
  all.push_back({"L = 1", support::random_model(3000, {5}, {1}, 41), true});
  all.push_back({"L = 6", support::random_model(2000, {3, 2}, {2, 3}, 42), true});
  all.push_back({"L = 1 ragged", with_ragged_rows(ref::random_model(3000, {5}, {1}, 8, 0.9, 43)), false});
  all.push_back({"L = 6 ragged", with_ragged_rows(ref::random_model(2500, {3, 2}, {2, 3}, 8, 0.9, 44)), false});
  all.push_back({"L = 6 masked", ref::masked_random_model({2500, {3, 2}, {2, 3}, 6, 0.9, 0.3}, 45), false});
  return all;
}

}  // namespace

TEST_CASE("an improvement pass copying its choices leaves select_rows' copy of the new policy") {
  for (const Case& c : cases()) {
    const Model& m = c.model;
    CAPTURE(c.name);
    REQUIRE(m.transitions.nnz() >= (1u << 15));
    REQUIRE(m.transitions.uniform_groups() == c.uniform);
    for (const unsigned threads : {1u, 2u}) {
      CAPTURE(threads);
      const PhaseOperators ops(m, threads);
      PhaseOperators::Workspace ws = ops.workspace(), plain_ws = ops.workspace();
      PeriodicPolicy pi = ops.layout().initial_policy();
      ops.layout().make_available(m, pi);
      PeriodicPolicy plain_pi = pi;
      ValueTables W = ops.layout().zero_tables(), plain_W = W;
      ws.copy_choices = true;
      // Three passes: the first copy, then copies over it as the policy settles.
      for (int pass = 0; pass < 3; ++pass) {
        CAPTURE(pass);
        for (int k = 0; k < 3; ++k) ops.evaluation_cycle(pi, W, ws), ops.evaluation_cycle(plain_pi, plain_W, plain_ws);
        std::uint64_t changed = 0;
        for (std::uint32_t t = m.period(); t-- > 0;) {
          const SweepStats a = ops.improve_optimal_phase(t, W, pi, 0.0, ws);
          const SweepStats b = ops.improve_optimal_phase(t, plain_W, plain_pi, 0.0, plain_ws);
          CHECK(a.change.low == b.change.low);
          CHECK(a.change.high == b.change.high);
          CHECK(a.changed == b.changed);
          changed += a.changed;
        }
        if (pass < 2) CHECK(changed > 0);  // the copy over an earlier one has rows to rewrite
        CHECK(pi.actions == plain_pi.actions);
        const auto w = W.flat(), plain_w = plain_W.flat();
        CHECK(std::equal(w.begin(), w.end(), plain_w.begin(), plain_w.end()));
        CHECK(ws.selected.of(pi));
        SelectedRows separate;
        REQUIRE(ops.select_rows(pi, separate, ~std::uint64_t{0}));
        require_same_rows(ws.selected, separate);
        if (c.name.find("ragged") != std::string::npos)  // the threads' ranges were moved together
          CHECK(separate.phase[0].rows.nnz() < m.schedule.fixed_count(0) * m.transitions.longest_rows());
        CHECK(plain_ws.selected.phase.empty());
      }
      // A pass over select_rows' copy of an earlier policy updates that copy.
      PhaseOperators::Workspace over = ops.workspace();
      PeriodicPolicy first = ops.layout().initial_policy();
      ops.layout().make_available(m, first);
      REQUIRE(ops.select_rows(first, over.selected, ~std::uint64_t{0}));
      over.copy_choices = true;
      PeriodicPolicy p = pi;
      ValueTables V = W;
      for (std::uint32_t t = m.period(); t-- > 0;) ops.improve_optimal_phase(t, V, p, 0.0, over);
      SelectedRows separate;
      REQUIRE(ops.select_rows(p, separate, ~std::uint64_t{0}));
      require_same_rows(over.selected, separate);
      CHECK_FALSE(over.selected.of(ops.layout().random_policy(7)));
    }
  }
}

TEST_CASE("a solve whose passes copy their choices is the solve that sweeps the model's rows") {
  for (const Case& c : cases()) {
    const Model& m = c.model;
    CAPTURE(c.name);
    const PhaseOperators ops(m, 2);
    SolveOptions copying, in_place;
    copying.limits.tolerance = in_place.limits.tolerance = 1e-6;
    copying.evaluation = in_place.evaluation = Evaluation::sweeps;
    in_place.limits.memory_limit = m.bytes() + value_table_bytes(m) + 64;  // no room for any copy
    const SolveResult a = solve_ap_pi(ops, copying), b = solve_ap_pi(ops, in_place);
    if (ops.contraction_modulus() >= kPassCopyModulus)  // every pass copies
      CHECK(a.work.row_copies >= a.outcome.iterations);
    CHECK(b.work.row_copies == 0);
    CHECK(a.outcome.status == b.outcome.status);
    CHECK(a.outcome.iterations == b.outcome.iterations);
    CHECK(a.outcome.sweeps == b.outcome.sweeps);
    CHECK(a.outcome.error_bound == b.outcome.error_bound);
    CHECK(a.values == b.values);
    CHECK(a.policy.actions == b.policy.actions);
    CHECK(a.work.evaluation_entries == b.work.evaluation_entries);
    CHECK(a.outcome.converged());
  }
}
