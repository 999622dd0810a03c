// Action elimination in AP-PI's improvement (docs/algorithms.md, "Action elimination"): every
// AP-PI configuration gives the optimum with it on and off, within the same kind of certified
// bound; every candidate it eliminated is strictly below its entry's optimum (reference value
// iteration); its counters account for every entry and candidate of every improvement phase.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "apsolve/solvers.hpp"
#include "reference.hpp"
#include "solver_configs.hpp"

using namespace apsolve;

namespace {

// Q*_t(s, a) from the reference optimum: R + gamma sum P V*_{t+1}(s', prev = a).
double q_star(const Model& m, const ref::Optimum& opt, std::uint32_t t, std::uint32_t s, std::uint32_t a) {
  const TransitionMatrix& P = m.transitions;
  const std::uint64_t r = std::uint64_t{s} * m.num_actions() + a;
  double acc = 0.0;
  for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j)
    acc += P.value()[j] * opt.at(t + 1, P.column()[j], a);
  return m.reward[r] + m.discount * acc;
}

}  // namespace

TEST_CASE("action elimination: the optimum with and without it, in every AP-PI configuration") {
  struct Shape {
    std::uint32_t S;
    std::vector<std::uint32_t> n, c;
    std::uint32_t succ;
    double g;
  };
  const std::vector<Shape> shapes{
      {40, {5}, {1}, 4, 0.9},             // a standard MDP: |A| = 5
      {30, {3, 3}, {1, 2}, 3, 0.9},       // L = 2, one factor fixed at phase 1
      {20, {2, 2, 3}, {1, 2, 3}, 2, 0.95},  // L = 6, |A| = 12 (two mask bytes)
      {25, {4, 2}, {2, 3}, 5, 0.8},
  };
  std::uint64_t seed = 3500;
  std::uint64_t eliminated_total = 0;
  for (const Shape& sh : shapes) {
    const Model m = ref::random_model(sh.S, sh.n, sh.c, sh.succ, sh.g, seed++);
    const ref::Digits d(m);
    const ref::Optimum opt = ref::augmented_optimum(m, d);
    const std::uint32_t L = m.period(), S = m.num_states(), A = m.num_actions();
    for (const auto& cfg : ref::all_configs()) {
      CAPTURE(cfg.name);
      CAPTURE(seed);
      if (cfg.value_iteration) {  // AP-VI has no improvement to eliminate from: refused, not ignored
        SolveOptions o;
        o.elimination = true;
        CHECK_THROWS_AS(solve_ap_vi(m, o), std::invalid_argument);
        continue;
      }
      for (const double tol : {1e-9, 1e-4}) {
        CAPTURE(tol);
        SolveOptions o;
        o.limits.tolerance = tol;
        o.evaluation = cfg.evaluation;
        o.limits.max_iterations = 100000;
        o.elimination = true;
        const SolveResult on = solve_ap_pi(m, o);
        o.elimination = false;
        const SolveResult off = solve_ap_pi(m, o);
        REQUIRE(on.outcome.converged());
        REQUIRE(off.outcome.converged());
        CHECK(off.eliminated.empty());
        CHECK(off.work.eliminated_entries == 0);
        for (std::uint32_t s = 0; s < S; ++s) {
          const double v = opt.at(0, s, 0);
          CHECK(std::abs(on.values[s] - v) <= on.outcome.error_bound + opt.bound + 1e-11 * (1 + std::abs(v)));
          CHECK(std::abs(off.values[s] - v) <= off.outcome.error_bound + opt.bound + 1e-11 * (1 + std::abs(v)));
        }
        // The returned policy's own exact value is the optimum's, as without elimination.
        SolveOptions direct;
        direct.evaluation = Evaluation::direct;
        const EvaluationResult ev = evaluate_policy(m, on.policy, evaluation_options(direct));
        CHECK(ev.objective == doctest::Approx(ref::dot_initial(m, ref::augmented_optimum(m))).epsilon(1e-3));
        // Every improvement phase reads or skips each entry and candidate exactly once.
        const WorkCounts& w = on.work;
        CHECK(w.improvement_entries + w.eliminated_entries == w.improvement_phases * m.transitions.nnz());
        CHECK(w.improvement_candidates + w.eliminated_candidates == w.improvement_phases * std::uint64_t{S} * A);
        CHECK(w.improvement_phases == on.outcome.iterations * L);
        // Sound: an eliminated candidate is strictly below the optimum of its entry.
        REQUIRE(on.eliminated.size() == L);
        const std::uint32_t B = (A + 7) / 8;
        for (std::uint32_t t = 0; t < L; ++t)
          for (std::uint32_t s = 0; s < S; ++s)
            for (std::uint32_t a = 0; a < A; ++a) {
              if (!(on.eliminated[t][std::uint64_t{s} * B + a / 8] >> (a % 8) & 1)) continue;
              ++eliminated_total;
              const double best = opt.at(t, s, a);  // the entry of a's own fixed part
              CAPTURE(t);
              CAPTURE(s);
              CAPTURE(a);
              CHECK(q_star(m, opt, t, s, a) < best - 2 * opt.bound - 1e-12 * (1 + std::abs(best)));
            }
      }
    }
  }
  CHECK(eliminated_total > 0);  // the soundness checks above are not vacuous
}

TEST_CASE("action elimination: a pass's skipped rows change nothing in that pass, and every gap code stays a floor") {
  // Policy iteration with partial evaluations (1 to 40 cycles, so the tables move by varying
  // amounts between passes), once with elimination's skipping and gap codes (never settled: only
  // the pass-local test skips) and once without: every pass must give the same policy, range
  // and gain; every recorded gap code's floor is at most the candidate's true gap below its
  // entry's best (from the full Q table).
  struct Shape {
    std::uint32_t S;
    std::vector<std::uint32_t> n, c;
    std::uint32_t succ;
    double g;
  };
  const std::vector<Shape> shapes{{300, {5}, {1}, 6, 0.9}, {120, {3, 3}, {1, 2}, 4, 0.9}, {60, {2, 2, 3}, {1, 2, 3}, 3, 0.95}};
  std::uint64_t seed = 3510, skipped = 0;
  for (const Shape& sh : shapes) {
    const Model m = ref::random_model(sh.S, sh.n, sh.c, sh.succ, sh.g, seed++);
    const PhaseOperators ops(m, 1);
    PhaseOperators::Workspace on = ops.workspace(), off = ops.workspace();
    ops.enable_elimination(on);
    const std::uint32_t L = m.period(), S = m.num_states(), A = m.num_actions();
    PeriodicPolicy pon = ops.layout().initial_policy(), poff = pon;
    ValueTables W = ops.layout().zero_tables();
    std::uint64_t cycles = 7;
    for (int pass = 0; pass < 12; ++pass) {
      CAPTURE(seed);
      CAPTURE(pass);
      cycles = cycles * 13 % 41 + 1;
      for (std::uint64_t k = 0; k < cycles; ++k) ops.evaluation_cycle(poff, W, off);
      const double tie = pass % 3 == 0 ? 1e-3 : 1e-12;
      for (std::uint32_t t = 0; t < L; ++t) {
        const SweepStats a = ops.improve_phase(t, W, pon, tie, true, on);
        const SweepStats b = ops.improve_phase(t, W, poff, tie, true, off);
        REQUIRE(pon.actions[t] == poff.actions[t]);
        CHECK(a.change.low == b.change.low);
        CHECK(a.change.high == b.change.high);
        CHECK(a.max_gain == b.max_gain);
        CHECK(a.changed == b.changed);
        CHECK(a.entries + a.eliminated_entries == b.entries);
        skipped += a.eliminated_entries;
        // The codes: floors of the gaps below the entry's best.
        std::vector<double> Q;
        ops.q_table(t, W, Q);
        const PhaseTables& pt = ops.phase_tables(t);
        for (std::uint32_t s = 0; s < S; ++s)
          for (std::uint32_t x = 0; x < pt.fixed_count; ++x) {
            double best = -INFINITY;
            for (std::uint32_t f = 0; f < pt.free_count; ++f) best = std::max(best, Q[std::uint64_t{s} * A + pt.fixed_base[x] + pt.free_offset[f]]);
            for (std::uint32_t f = 0; f < pt.free_count; ++f) {
              const std::uint32_t act = pt.fixed_base[x] + pt.free_offset[f];
              const int code = on.elimination.pending[t][std::uint64_t{s} * A + act];
              if (code == 0) continue;
              CAPTURE(act);
              CHECK(std::exp2((code - 130) / 2.0) <= (best - Q[std::uint64_t{s} * A + act]) * (1 + 1e-12));
            }
          }
      }
    }
  }
  CHECK(skipped > 0);  // the pass-local test skipped rows: the equalities above are not vacuous
}

TEST_CASE("action elimination skips most of the improvement work on a larger standard MDP") {
  // 2000 states, 5 actions, 10 successors: after the first improvements most candidates are far
  // below the best, so most rows of the later passes are skipped.
  const Model m = ref::random_model(2000, {5}, {1}, 10, 0.9, 35);
  SolveOptions o;
  o.limits.tolerance = 1e-8;
  o.evaluation = Evaluation::sweeps;
  o.elimination = true;
  const SolveResult on = solve_ap_pi(m, o);
  o.elimination = false;
  const SolveResult off = solve_ap_pi(m, o);
  REQUIRE(on.outcome.converged());
  REQUIRE(off.outcome.converged());
  CHECK(on.policy.actions == off.policy.actions);  // random rewards: no ties within the bound
  CHECK(on.work.eliminated_entries > 0);
  CHECK(on.work.eliminated_entries * 3 > on.work.improvement_entries);  // more than a quarter skipped
  CHECK(std::abs(on.objective - off.objective) <= on.outcome.error_bound + off.outcome.error_bound);
}

TEST_CASE("action elimination: its masks are counted in the workspace only where it is on") {
  // L = 2, |A| = 12: two 2-byte masks (eliminated, chosen) and 12 gap codes per phase and
  // state, 12 codes per state a pass writes, and a copy of the tables: phase 0 frees both factors (X_0 = 1), phase 1 keeps the
  // 4-valued one (X_1 = 4), so 5 doubles per state.
  const Model m = ref::random_model(100, {3, 4}, {1, 2}, 3, 0.9, 36);
  const std::uint64_t off = PhaseOperators::workspace_bytes(m, 2), on = PhaseOperators::workspace_bytes(m, 2, true);
  CHECK(on - off == std::uint64_t{2 * 2 + 12} * 2 * 100 + std::uint64_t{12} * 100 + std::uint64_t{1 + 4} * 100 * 8);
  CHECK(solver_bytes(m, Limits{}, true) - solver_bytes(m, Limits{}) == on - off);
  // What enable_elimination allocates is what the count adds.
  const PhaseOperators ops(m, 2);
  PhaseOperators::Workspace ws = ops.workspace();
  ops.enable_elimination(ws);
  std::uint64_t bytes = 0;
  for (std::uint32_t t = 0; t < m.period(); ++t)
    bytes += ws.elimination.eliminated[t].size() + ws.elimination.pending[t].size() + ws.elimination.chosen[t].size();
  bytes += ws.elimination.fresh.size() + ws.elimination.previous.flat().size() * sizeof(double);
  CHECK(bytes == on - off);
}
