// The serial engine's evaluation: solver loops' evaluate() (a provisional Krylov choice sweeps
// first; the linear solve warm-starts; the sweeps certify) with the direct and Krylov solves as
// its linear-solve hook.
#include "apsolve/limits.hpp"
#include "solvers/evaluation/evaluation_paths.hpp"
#include "solvers/loops.hpp"
#include "solvers/serial_engine.hpp"

namespace apsolve {

std::uint64_t row_copy_budget(const Model& m, const EvaluationChoice& choice, std::uint64_t memory_limit) {
  // The linear system a direct or Krylov choice may build is kept out of the budget, so the
  // copy and the system never both outgrow the limit.
  const std::uint64_t in_use = add_sat(m.bytes(), value_table_bytes(m));
  const std::uint64_t system = choice.method == Evaluation::sweeps ? 0 : linear_system_bytes(m, choice.method);
  const std::uint64_t reserved = add_sat(in_use, system);
  return memory_limit > reserved ? memory_limit - reserved : 0;
}

EvaluationStep serial_evaluation(const PhaseOperators& ops, const PeriodicPolicy& pi, ValueTables& W,
                                 const EvaluationChoice& choice, double tolerance, std::uint64_t sweep_budget,
                                 const std::atomic<bool>* stop, std::uint64_t memory_limit,
                                 PhaseOperators::Workspace& ws,
                                 const std::function<void(const EvaluationStep&)>& on_cycle) {
  const Model& m = ops.model();
  const std::uint64_t in_use = add_sat(m.bytes(), value_table_bytes(m));
  SerialEngine engine(ops, ws, row_copy_budget(m, choice, memory_limit));
  return loops::evaluate(engine, choice, pi, W, tolerance, sweep_budget, stop,
                         [&](const PeriodicPolicy& p, ValueTables& tables, double target) {
    // Beside the model and the tables, as choose_evaluation counts it for `auto`.
    check_memory(choice.method == Evaluation::direct ? "the direct evaluation (its linear system, the model and the value tables)"
                                                     : "the Krylov evaluation (its linear system, the model and the value tables)",
                 add_sat(in_use, linear_system_bytes(m, choice.method)), memory_limit);
    choice.method == Evaluation::direct ? solve_direct(ops, p, tables, memory_limit) : solve_krylov(ops, p, tables, target);
  }, on_cycle);
}

}  // namespace apsolve
