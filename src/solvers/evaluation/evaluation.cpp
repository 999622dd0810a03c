// Policy evaluation for an L-periodic policy: the dispatch between the direct and Krylov solves
// of the L-cyclic system (solvers/evaluation/evaluation_paths.hpp), which only warm-start, and the cyclic
// sweeps (Corollary 1) that every evaluation ends with, since they certify its bound.
#include <chrono>
#include <stdexcept>

#include "apsolve/limits.hpp"
#include "apsolve/solvers.hpp"
#include "solvers/evaluation/evaluation_paths.hpp"
#include "solvers/loops.hpp"

namespace apsolve {

EvaluationStep evaluate_in_place(const PhaseOperators& ops, const PeriodicPolicy& pi,
                                 ValueTables& W, Evaluation method, double tolerance,
                                 std::uint64_t sweep_budget, const std::atomic<bool>* stop,
                                 std::uint64_t memory_limit) {
  PhaseOperators::Workspace ws = ops.workspace();
  memory_limit = memory_limit_or_default(memory_limit);
  const EvaluationChoice choice = method == Evaluation::automatic ? choose_evaluation(ops.model(), memory_limit)
                                                                  : EvaluationChoice{method, "requested"};
  return evaluate_in_place(ops, pi, W, choice, tolerance, sweep_budget, stop, memory_limit, ws);
}

EvaluationStep evaluate_in_place(const PhaseOperators& ops, const PeriodicPolicy& pi,
                                 ValueTables& W, const EvaluationChoice& choice, double tolerance,
                                 std::uint64_t sweep_budget, const std::atomic<bool>* stop,
                                 std::uint64_t memory_limit, PhaseOperators::Workspace& ws,
                                 const std::function<void(const EvaluationStep&)>& on_cycle) {
  // O(entries), once per evaluation: the direct and Krylov systems read pi unchecked.
  ops.layout().check(pi, true, &ops.model());
  memory_limit = memory_limit_or_default(memory_limit);
  if (choice.method == Evaluation::automatic)
    throw std::invalid_argument("evaluate_in_place: the choice must be resolved (choose_evaluation)");
  return serial_evaluation(ops, pi, W, choice, tolerance, sweep_budget, stop, memory_limit, ws, on_cycle);
}

EvaluationResult evaluate_policy(const Model& model, const PeriodicPolicy& policy,
                                 const EvaluationOptions& options) {
  TableLayout(model.schedule, model.num_states()).check(policy, true, &model);
  check_memory("evaluating the policy", solver_bytes(model, options.limits), options.limits.memory_bytes());
  const PhaseOperators ops(model, options.limits.threads);
  return evaluate_policy(ops, policy, options);
}

EvaluationResult evaluate_policy(const PhaseOperators& ops, const PeriodicPolicy& policy,
                                 const EvaluationOptions& options) {
  const auto start = loops::clock::now();
  const Model& model = ops.model();
  const Limits& limits = options.limits;
  EvaluationResult res;
  res.tables = ops.layout().zero_tables();
  // Each cycle is the evaluation's outer iteration: the progress callback sees every one.
  const auto report = [&](const EvaluationStep& s) {
    limits.progress({"evaluation", 0, s.sweeps, s.residual, s.bound, loops::since(start), 0});
  };
  PhaseOperators::Workspace ws = ops.workspace();
  const EvaluationChoice choice = options.evaluation == Evaluation::automatic
                                      ? choose_evaluation(model, limits.memory_bytes())
                                      : EvaluationChoice{options.evaluation, "requested"};
  const EvaluationStep step = evaluate_in_place(
      ops, policy, res.tables, choice, limits.tolerance, solve_caps(model, limits).sweeps,
      limits.stop, limits.memory_bytes(), ws,
      limits.progress ? std::function<void(const EvaluationStep&)>(report) : nullptr);
  res.outcome.status = step.status;
  res.outcome.error_bound = step.bound;
  res.outcome.sweeps = step.sweeps;
  res.values.assign(res.tables[0].begin(), res.tables[0].end());
  for (std::uint32_t s = 0; s < model.num_states(); ++s) res.objective += model.initial[s] * res.values[s];
  res.outcome.seconds = loops::since(start);
  return res;
}

}  // namespace apsolve
