// Policy evaluation for an L-periodic policy: the dispatch between the direct and Krylov solves
// of the L-cyclic system (solvers/evaluation_paths.hpp), which only warm-start, and the cyclic
// sweeps (Corollary 1) that every evaluation ends with, since they certify its bound.
#include <chrono>
#include <stdexcept>

#include "apsolve/limits.hpp"
#include "apsolve/solvers.hpp"
#include "solvers/evaluation_paths.hpp"

namespace apsolve {

EvaluationStep evaluate_in_place(const PhaseOperators& ops, const PeriodicPolicy& pi,
                                 ValueTables& W, Evaluation method, double tolerance,
                                 std::uint64_t sweep_budget, const std::atomic<bool>* stop,
                                 std::uint64_t memory_limit) {
  PhaseOperators::Workspace ws = ops.workspace();
  if (memory_limit == 0) memory_limit = default_memory_limit();
  const EvaluationChoice choice = method == Evaluation::automatic ? choose_evaluation(ops.model(), memory_limit)
                                                                  : EvaluationChoice{method, "requested"};
  return evaluate_in_place(ops, pi, W, choice, tolerance, sweep_budget, stop, memory_limit, ws);
}

EvaluationStep evaluate_in_place(const PhaseOperators& ops, const PeriodicPolicy& pi,
                                 ValueTables& W, const EvaluationChoice& choice, double tolerance,
                                 std::uint64_t sweep_budget, const std::atomic<bool>* stop,
                                 std::uint64_t memory_limit, PhaseOperators::Workspace& ws) {
  // O(entries), once per evaluation: the direct and Krylov systems read pi unchecked.
  ops.layout().check(pi);
  if (memory_limit == 0) memory_limit = default_memory_limit();
  if (choice.method == Evaluation::automatic)
    throw std::invalid_argument("evaluate_in_place: the choice must be resolved (choose_evaluation)");
  return serial_evaluation(ops, pi, W, choice, tolerance, sweep_budget, stop, memory_limit, ws);
}

EvaluationResult evaluate_policy(const Model& model, const PeriodicPolicy& policy,
                                 const SolveOptions& options) {
  TableLayout(model.schedule, model.num_states()).check(policy);
  check_memory("evaluating the policy", solver_bytes(model, options),
               options.memory_limit ? options.memory_limit : default_memory_limit());
  const PhaseOperators ops(model, options.threads);
  return evaluate_policy(ops, policy, options);
}

EvaluationResult evaluate_policy(const PhaseOperators& ops, const PeriodicPolicy& policy,
                                 const SolveOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const Model& model = ops.model();
  const std::uint64_t limit = options.memory_limit ? options.memory_limit : default_memory_limit();
  EvaluationResult res;
  res.tables = ops.layout().zero_tables();
  const EvaluationStep step = evaluate_in_place(ops, policy, res.tables, options.evaluation,
                                                options.tolerance, solve_caps(model, options).sweeps, options.stop, limit);
  res.status = step.status;
  res.converged = step.status == Status::converged;
  res.error_bound = step.bound;
  res.sweeps = step.sweeps;
  res.values.assign(res.tables[0].begin(), res.tables[0].end());
  for (std::uint32_t s = 0; s < model.num_states(); ++s) res.objective += model.initial[s] * res.values[s];
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

}  // namespace apsolve
