// AP-VI: cyclic c-persistent value iteration with T*_t (Eq. 11); each cycle applies H*_0
// (Eq. 12), a gamma^L contraction (Lemma 2), which gives the stopping rule and the bound.
#include <chrono>
#include <cmath>

#include "apsolve/limits.hpp"
#include "apsolve/solvers.hpp"
#include "solvers/certify.hpp"

namespace apsolve {

SolveResult solve_ap_vi(const Model& model, const SolveOptions& options) {
  const std::uint64_t limit = options.memory_limit ? options.memory_limit : default_memory_limit();
  check_memory("AP-VI's value and policy tables", solver_bytes(model, options), limit);
  const PhaseOperators ops(model, options.threads);
  return solve_ap_vi(ops, options);
}

SolveResult solve_ap_vi(const PhaseOperators& ops, const SolveOptions& options) {
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  auto since = [](clock::time_point t0) { return std::chrono::duration<double>(clock::now() - t0).count(); };
  const Model& model = ops.model();
  const std::uint32_t L = model.period(), S = model.num_states();
  SolveResult res;
  res.method = "ap-vi";
  ValueTables W = ops.zero_tables();
  PhaseOperators::Workspace ws = ops.workspace();
  res.status = Status::iteration_limit;
  res.caps = solve_caps(model, options);
  double bound = INFINITY;
  while (res.iterations < res.caps.iterations && res.sweeps < res.caps.sweeps) {
    if (options.stop && options.stop->load()) { res.status = Status::interrupted; break; }
    const double residual = ops.optimal_cycle(W, ws);
    ++res.iterations, ++res.sweeps;
    const CycleBound cb = certified_bound(ops.contraction_modulus(), residual, ops.rounding_allowance(max_abs_tables(W)));
    bound = cb.bound;
    res.history.push_back({res.iterations, res.sweeps, 0, residual, bound, since(start)});
    if (options.progress) options.progress({"ap-vi", res.iterations, res.sweeps, residual, bound, since(start), 0});
    if (bound <= options.tolerance) { res.status = Status::converged; break; }
    if (cb.precision_limit) { res.status = Status::precision_limit; break; }
  }
  if (res.status == Status::iteration_limit && res.sweeps >= res.caps.sweeps &&
      res.iterations < res.caps.iterations)
    res.status = Status::sweep_limit;
  res.evaluation_seconds = since(start);
  // Greedy policy w.r.t. the final tables (Eq. 8); ties go to the lowest index.
  const auto t_imp = clock::now();
  res.policy = ops.initial_policy();
  for (std::uint32_t t = 0; t < L; ++t) ops.improve_phase(t, W, res.policy, 0.0, false, ws);
  res.improvement_seconds = since(t_imp);
  res.converged = res.status == Status::converged;
  res.values = W[0];
  res.error_bound = res.iterations == 0 ? certify(ops, W, ws).bound : bound;
  for (std::uint32_t s = 0; s < S; ++s) res.objective += model.initial[s] * res.values[s];
  res.seconds = since(start);
  return res;
}

}  // namespace apsolve
