// The sweep path of the evaluation: the solver loops' sweep() on the serial engine.
#include "apsolve/limits.hpp"
#include "solvers/evaluation_paths.hpp"
#include "solvers/loops.hpp"
#include "solvers/serial_engine.hpp"

namespace apsolve {

EvaluationStep sweep_evaluation(const PhaseOperators& ops, const PeriodicPolicy& pi, ValueTables& W,
                                double tolerance, std::uint64_t sweep_budget, const std::atomic<bool>* stop,
                                std::uint64_t memory_limit, PhaseOperators::Workspace& ws) {
  const Model& m = ops.model();
  // From the second cycle on the sweeps stream a copy of the policy's rows (ws.selected),
  // where it fits in the memory limit beside the model and the tables.
  const std::uint64_t in_use = add_sat(m.bytes(), value_table_bytes(m));
  SerialEngine engine(ops, ws, memory_limit > in_use ? memory_limit - in_use : 0);
  return loops::sweep(engine, pi, W, tolerance, sweep_budget, stop);
}

}  // namespace apsolve
