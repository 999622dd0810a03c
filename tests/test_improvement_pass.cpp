// AP-PI's improvement pass fused with an optimality cycle (docs/algorithms.md, "The improvement
// pass"): it writes exactly the tables optimal_cycle writes and chooses what improve_phase
// chooses from the tables each phase reads, so the certificate it gives equals certify's bit for
// bit; whole solves still reach the reference optimum within their certified bound.
#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "apsolve/operators.hpp"
#include "apsolve/solvers.hpp"
#include "reference.hpp"
#include "solvers/loops.hpp"
#include "solvers/serial_engine.hpp"

using namespace apsolve;

namespace {

struct Case {
  std::string name;
  Model model;
};

// L = 1 and Figure 1's persistence (2, 3) (L = 6), unmasked and masked; `large`: nnz >= 2^15,
// so that 2 threads run the parallel sweeps.
std::vector<Case> cases(bool large) {
  const std::uint32_t S1 = large ? 3000 : 200, S6 = large ? 2500 : 60;
  std::vector<Case> all;
  all.push_back({"L = 1", ref::random_model(S1, {5}, {1}, 4, 0.9, 1801)});
  all.push_back({"L = 6", ref::random_model(S6, {3, 2}, {2, 3}, 4, 0.9, 1802)});
  all.push_back({"L = 1 masked", ref::masked_random_model({S1, {5}, {1}, 4, 0.9, 0.3}, 1803)});
  all.push_back({"L = 6 masked", ref::masked_random_model({S6, {3, 2}, {2, 3}, 4, 0.9, 0.3}, 1804)});
  return all;
}

bool same_tables(const ValueTables& a, const ValueTables& b) {
  const auto x = a.flat(), y = b.flat();
  return std::equal(x.begin(), x.end(), y.begin(), y.end());
}

}  // namespace

TEST_CASE("improvement pass: its certificate is certify's, bit for bit, and its choices are improve_phase's") {
  for (const Case& c : cases(true)) {
    for (const unsigned threads : {1u, 2u}) {
      CAPTURE(c.name);
      CAPTURE(threads);
      const Model& m = c.model;
      const PhaseOperators ops(m, threads);
      REQUIRE(m.transitions.nnz() >= (1u << 15));
      PhaseOperators::Workspace ws = ops.workspace();
      PeriodicPolicy pi = ops.layout().initial_policy();
      ops.layout().make_available(m, pi);
      ValueTables W = ops.layout().zero_tables();
      for (const int cycles : {3, 40}) {
        CAPTURE(cycles);
        for (int k = 0; k < cycles; ++k) ops.evaluation_cycle(pi, W, ws);
        const double tie = 1e-12 * std::max(1.0, max_abs_tables(W));
        // certify: a cycle of its own.
        ValueTables W1 = W;
        PhaseOperators::Workspace ws1 = ops.workspace();
        SerialEngine e1(ops, ws1);
        const Certificate by_cycle = loops::certify(e1, W1);
        // The pass, then the certificate of the cycle it was.
        ValueTables W2 = W;
        PeriodicPolicy p2 = pi;
        PhaseOperators::Workspace ws2 = ops.workspace();
        SerialEngine e2(ops, ws2);
        std::vector<double> before(W2[0].begin(), W2[0].end());
        const loops::ImprovementPass pass = loops::improvement_pass(e2, p2, W2, tie);
        const Certificate by_pass = loops::cycle_certificate(e2, std::move(before), pass.change, W2);
        CHECK(by_pass.values == by_cycle.values);
        CHECK(by_pass.bound == by_cycle.bound);
        CHECK(by_pass.residual == by_cycle.residual);
        CHECK(same_tables(W1, W2));
        CHECK(ws2.work.optimal_phases == 0);  // no second cycle
        CHECK(ws2.work.improvement_phases == m.period());
        // The choices: improve_phase on the tables each phase read, phase by phase.
        ValueTables W3 = W;
        PeriodicPolicy p3 = pi;
        std::uint64_t changed = 0;
        for (std::uint32_t t = m.period(); t-- > 0;) {
          changed += ops.improve_phase(t, W3, p3, tie, true, ws).changed;
          ops.optimal_phase(t, W3, ws);
        }
        CHECK(p2.actions == p3.actions);
        CHECK(pass.changed == changed);
        CHECK(changed > 0);  // the start policy is not optimal: the choices are not vacuous
      }
    }
  }
}

TEST_CASE("improvement pass: AP-PI solves to the reference optimum within its bound, with and without elimination") {
  for (const Case& c : cases(false)) {
    const Model& m = c.model;
    const ref::Optimum opt = ref::augmented_optimum(m, ref::Digits(m));
    const double v_star = ref::dot_initial(m, ref::augmented_optimum(m));
    for (const bool elimination : {false, true}) {
      CAPTURE(c.name);
      CAPTURE(elimination);
      SolveOptions o;
      o.limits.tolerance = 1e-8;
      o.elimination = elimination;
      const SolveResult r = solve_ap_pi(m, o);
      REQUIRE(r.outcome.converged());
      CHECK(r.outcome.error_bound <= 1e-8);
      for (std::uint32_t s = 0; s < m.num_states(); ++s) {
        const double v = opt.at(0, s, 0);
        CHECK(std::abs(r.values[s] - v) <= r.outcome.error_bound + opt.bound + 1e-12 * (1 + std::abs(v)));
      }
      // The returned policy's own exact value is the optimum's.
      SolveOptions direct;
      direct.evaluation = Evaluation::direct;
      const EvaluationResult ev = evaluate_policy(m, r.policy, evaluation_options(direct));
      CHECK(ev.objective == doctest::Approx(v_star).epsilon(1e-9));
      CHECK(r.objective == doctest::Approx(v_star).epsilon(1e-9));
      // Without elimination the last iteration's certificate came from its pass: no optimality cycle.
      if (!elimination) CHECK(r.work.optimal_phases == 0);
    }
  }
}
