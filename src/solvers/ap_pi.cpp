// AP-PI, Algorithm 1: evaluate the L-periodic policy (warm-started), improve every phase by
// Eq. 8, stop when no phase changes and the certified bound meets the tolerance. The loop is
// solvers/loops.hpp's, on the serial engine.
#include "apsolve/limits.hpp"
#include "apsolve/solvers.hpp"
#include "solvers/evaluation/evaluation_paths.hpp"
#include "solvers/loops.hpp"
#include "solvers/serial_engine.hpp"

static_assert(apsolve::loops::Engine<apsolve::SerialEngine>);  // the loops' contract, checked

namespace apsolve {

SolveResult solve_ap_pi(const Model& model, const SolveOptions& options) {
  check_memory("AP-PI's value and policy tables", solver_bytes(model, options.limits, options.elimination),
               options.limits.memory_bytes());
  const PhaseOperators ops(model, options.limits.threads);
  return solve_ap_pi(ops, options);
}

SolveResult solve_ap_pi(const PhaseOperators& ops, const SolveOptions& options) {
  const auto start = loops::clock::now();
  const std::uint64_t limit = options.limits.memory_bytes();
  const Model& model = ops.model();
  SolveResult res;
  res.method = "ap-pi";
  res.policy = options.initial_policy_seed ? ops.layout().random_policy(*options.initial_policy_seed)
                                           : ops.layout().initial_policy();
  ops.layout().make_available(model, res.policy);  // pi^0 takes available actions only
  ValueTables W = ops.layout().zero_tables();
  PhaseOperators::Workspace ws = ops.workspace();
  if (options.elimination) ops.enable_elimination(ws);
  res.caps = solve_caps(model, options.limits);
  res.evaluation = options.evaluation == Evaluation::automatic
                       ? choose_evaluation(model, limit)
                       : EvaluationChoice{options.evaluation, "requested"};
  // The passes copy the rows they choose for the evaluations, within the evaluation's budget.
  SerialEngine engine(ops, ws, row_copy_budget(model, res.evaluation, limit));
  Certificate cert = loops::ap_pi(engine, options, res.policy, W, res, start,
                                  [&](const PeriodicPolicy& pi, ValueTables& tables, double target, std::uint64_t budget) {
    return evaluate_in_place(ops, pi, tables, res.evaluation, target, budget, options.limits.stop, limit, ws);
  });
  res.values = std::move(cert.values);
  for (std::uint32_t s = 0; s < model.num_states(); ++s) res.objective += model.initial[s] * res.values[s];
  res.work = ws.work;
  res.eliminated = std::move(ws.elimination.eliminated);
  res.outcome.seconds = loops::since(start);
  return res;
}

}  // namespace apsolve
