// AP-VI: cyclic c-persistent value iteration with T*_t (Eq. 11); each cycle applies H*_0
// (Eq. 12), a gamma^L contraction (Lemma 2), which gives the stopping rule and the bound.
// The loop is solvers/loops.hpp's, on the serial engine.
#include "apsolve/limits.hpp"
#include "apsolve/solvers.hpp"
#include "solvers/loops.hpp"
#include "solvers/serial_engine.hpp"

namespace apsolve {

SolveResult solve_ap_vi(const Model& model, const SolveOptions& options) {
  const std::uint64_t limit = options.memory_limit ? options.memory_limit : default_memory_limit();
  check_memory("AP-VI's value and policy tables", solver_bytes(model, options), limit);
  const PhaseOperators ops(model, options.threads);
  return solve_ap_vi(ops, options);
}

SolveResult solve_ap_vi(const PhaseOperators& ops, const SolveOptions& options) {
  const auto start = loops::clock::now();
  const Model& model = ops.model();
  SolveResult res;
  res.method = "ap-vi";
  ValueTables W = ops.layout().zero_tables();
  PhaseOperators::Workspace ws = ops.workspace();
  SerialEngine engine(ops, ws);
  res.caps = solve_caps(model, options);
  res.values = loops::ap_vi(engine, options, res.policy, W, res, start);
  for (std::uint32_t s = 0; s < model.num_states(); ++s) res.objective += model.initial[s] * res.values[s];
  res.work = ws.work;
  res.seconds = loops::since(start);
  return res;
}

}  // namespace apsolve
