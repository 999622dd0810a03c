// AP-VI: cyclic c-persistent value iteration with T*_t (Eq. 11); each cycle applies H*_0
// (Eq. 12), a gamma^L contraction (Lemma 2), which gives the stopping rule and the bound.
// The loop is solvers/loops.hpp's, on the serial engine.
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "apsolve/limits.hpp"
#include "apsolve/solvers.hpp"
#include "solvers/loops.hpp"
#include "solvers/serial_engine.hpp"

namespace apsolve {

void check_ap_vi_options(const SolveOptions& options) {
  std::string unused;
  if (options.evaluation != Evaluation::automatic)
    unused += fmt::format("{}an evaluation method ({})", unused.empty() ? "" : ", ", to_string(options.evaluation));
  if (options.tie_tolerance != SolveOptions{}.tie_tolerance)
    unused += fmt::format("{}a tie tolerance ({:g})", unused.empty() ? "" : ", ", options.tie_tolerance);
  if (options.elimination) unused += fmt::format("{}action elimination", unused.empty() ? "" : ", ");
  if (options.initial_policy_seed)
    unused += fmt::format("{}an initial-policy seed ({})", unused.empty() ? "" : ", ", *options.initial_policy_seed);
  if (!unused.empty())
    throw std::invalid_argument("AP-VI has no policy evaluation, improvement ties, action elimination or initial policy, "
                                "but was given " + unused + " (these are AP-PI's options)");
}

SolveResult solve_ap_vi(const Model& model, const SolveOptions& options) {
  check_ap_vi_options(options);
  check_memory("AP-VI's value and policy tables", solver_bytes(model, options.limits),
               options.limits.memory_bytes());
  const PhaseOperators ops(model, options.limits.threads);
  return solve_ap_vi(ops, options);
}

SolveResult solve_ap_vi(const PhaseOperators& ops, const SolveOptions& options) {
  check_ap_vi_options(options);
  const auto start = loops::clock::now();
  const Model& model = ops.model();
  SolveResult res;
  res.method = "ap-vi";
  ValueTables W = ops.layout().zero_tables();
  PhaseOperators::Workspace ws = ops.workspace();
  SerialEngine engine(ops, ws);
  res.caps = solve_caps(model, options.limits);
  res.values = loops::ap_vi(engine, options, res.policy, W, res, start);
  for (std::uint32_t s = 0; s < model.num_states(); ++s) res.objective += model.initial[s] * res.values[s];
  res.work = ws.work;
  res.outcome.seconds = loops::since(start);
  return res;
}

}  // namespace apsolve
