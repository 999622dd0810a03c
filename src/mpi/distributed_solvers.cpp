// AP-PI and AP-VI on DistributedOperators: the serial solvers' loops (src/solvers/ap_pi.cpp,
// ap_vi.cpp, evaluate_in_place, certify) with every decision taken on globally reduced numbers,
// so that all ranks run the same iterations and sweeps.
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "apsolve/mpi/distributed.hpp"

namespace apsolve::mpi {

namespace {

using clock = std::chrono::steady_clock;
double since(clock::time_point t0) { return std::chrono::duration<double>(clock::now() - t0).count(); }

constexpr double kGainFraction = 0.01;  // as in solve_ap_pi

bool stopped(const DistributedOperators& ops, const std::atomic<bool>* stop) {
  return ops.any(stop && stop->load(std::memory_order_relaxed));
}

EvaluationStep evaluate(const DistributedOperators& ops, const PeriodicPolicy& pi, ValueTables& W,
                        Evaluation method, double tolerance, std::uint64_t budget,
                        const std::atomic<bool>* stop) {
  if (method == Evaluation::krylov) ops.krylov_solve(pi, W, tolerance);
  EvaluationStep step{Status::sweep_limit, INFINITY, INFINITY, INFINITY, 0};
  while (step.sweeps < budget) {
    if (stopped(ops, stop)) return step.status = Status::interrupted, step;
    step.residual = ops.evaluation_cycle(pi, W);
    ++step.sweeps;
    const CycleBound cb = certified_bound(ops.local().contraction_modulus(), step.residual,
                                          ops.rounding_allowance(ops.max_abs(W[0])));
    step.bound = cb.bound;
    step.table_bound = cb.table_bound;
    if (step.bound <= tolerance) return step.status = Status::converged, step;
    if (cb.precision_limit) return step.status = Status::precision_limit, step;
  }
  return step;
}

// Every rank must run under the same caps and evaluation: both come from global figures.
SolveCaps global_caps(const DistributedOperators& ops, const SolveOptions& options) {
  const Model& m = ops.slice().local;
  double reward = 0.0;
  for (double r : m.reward) reward = std::max(reward, std::abs(r));
  return solve_caps(default_caps(m.discount, m.period(), ops.max(reward), options.tolerance), options);
}

double global_row_length(const DistributedOperators& ops) {
  const TransitionMatrix& P = ops.slice().local.transitions;
  const double rows = double(ops.sum(P.num_rows()));
  return rows > 0 ? double(ops.sum(P.nnz())) / rows : 1.0;
}

struct Certified {
  std::vector<double> values;  // owned rows of W_0 before the cycle
  double bound = 0.0;
};

Certified certify(const DistributedOperators& ops, ValueTables& W) {
  const std::uint32_t n = ops.slice().count;
  Certified c{{W[0].begin(), W[0].begin() + n}, 0.0};
  ops.optimal_cycle(W);
  double residual = 0.0;
  for (std::uint32_t s = 0; s < n; ++s) residual = std::max(residual, std::abs(W[0][s] - c.values[s]));
  c.bound = certified_bound(ops.local().contraction_modulus(), ops.max(residual),
                            ops.rounding_allowance(ops.max_abs(W))).table_bound;
  return c;
}

// values and policy to rank 0, objective from the gathered values in the serial order.
void finish(const DistributedOperators& ops, const std::vector<double>& owned_values,
            const PeriodicPolicy& pi, SolveResult& res) {
  res.values = ops.gather(owned_values, 1);
  res.policy.actions.resize(pi.period());
  for (std::uint32_t t = 0; t < pi.period(); ++t)
    res.policy.actions[t] = ops.gather(pi.actions[t], ops.local().fixed_count(t));
  res.objective = 0.0;
  if (ops.rank() == 0) {
    const std::vector<double> initial = ops.gather(ops.slice().local.initial, 1);
    for (std::size_t s = 0; s < res.values.size(); ++s) res.objective += initial[s] * res.values[s];
  } else {
    ops.gather(ops.slice().local.initial, 1);
  }
  MPI_Bcast(&res.objective, 1, MPI_DOUBLE, 0, ops.comm());
}

}  // namespace

SolveResult solve_ap_pi(const DistributedOperators& ops, const SolveOptions& options) {
  if (options.evaluation == Evaluation::direct)
    throw std::invalid_argument("apsolve-mpi has no direct evaluation; use --evaluation sweeps or krylov");
  const auto start = clock::now();
  const PhaseOperators& local = ops.local();
  const std::uint32_t L = local.period();
  SolveResult res;
  res.method = "ap-pi";
  PeriodicPolicy pi = local.initial_policy();  // random pi^0 is refused by the tool
  ValueTables W = local.zero_tables();
  Certified cert;
  bool certified = false;
  double floor_tol = options.tolerance / 4, gain = INFINITY;
  res.status = Status::iteration_limit;
  res.caps = global_caps(ops, options);
  // The MatShell system is matrix-free: only the contraction rule decides, not memory.
  res.evaluation = options.evaluation == Evaluation::automatic
                       ? choose_evaluation(local.model().discount, L, global_row_length(ops))
                       : EvaluationChoice{options.evaluation, "requested"};
  while (res.iterations < res.caps.iterations) {
    if (stopped(ops, options.stop)) { res.status = Status::interrupted; break; }
    const auto t_eval = clock::now();
    const double eval_tol = std::max(floor_tol, kGainFraction * gain);
    const EvaluationStep ev = evaluate(ops, pi, W, res.evaluation.method, eval_tol,
                                       res.caps.sweeps - res.sweeps, options.stop);
    res.evaluation_seconds += since(t_eval);
    res.sweeps += ev.sweeps;
    const bool at_floor = ev.status == Status::precision_limit;
    if (ev.status != Status::converged && !at_floor) { res.status = ev.status; break; }
    ++res.iterations;
    const bool precise = eval_tol <= floor_tol;
    const double tie = std::max(options.tie_tolerance * std::max(1.0, ops.max_abs(W)),
                                precise ? 2.0 * ev.table_bound : 0.0);
    const auto t_imp = clock::now();
    std::uint64_t changed = 0;
    gain = 0.0;
    for (std::uint32_t t = 0; t < L; ++t) {
      const SweepStats st = ops.improve_phase(t, W, pi, tie);
      changed += st.changed;
      gain = std::max(gain, st.max_gain);
    }
    res.improvement_seconds += since(t_imp);
    certified = false;
    double bound = INFINITY;
    if (changed == 0 && precise) {
      cert = certify(ops, W);
      certified = true;
      bound = cert.bound;
    }
    res.history.push_back({res.iterations, res.sweeps, changed, ev.residual, bound, since(start)});
    if (options.progress && ops.rank() == 0)
      options.progress({"ap-pi", res.iterations, res.sweeps, ev.residual, bound, since(start), changed});
    if (changed == 0) {
      if (!precise) { gain = 0.0; continue; }
      if (cert.bound <= options.tolerance) { res.status = Status::converged; break; }
      if (at_floor) { res.status = Status::precision_limit; break; }
      floor_tol = std::max(floor_tol / 16, ops.rounding_allowance(ops.max_abs(W)));
      gain = 0.0;
    }
  }
  if (res.status == Status::interrupted) return res;
  if (!certified) cert = certify(ops, W);
  res.converged = res.status == Status::converged;
  res.error_bound = cert.bound;
  finish(ops, cert.values, pi, res);
  res.seconds = since(start);
  return res;
}

SolveResult solve_ap_vi(const DistributedOperators& ops, const SolveOptions& options) {
  const auto start = clock::now();
  const PhaseOperators& local = ops.local();
  const std::uint32_t L = local.period();
  const double gL = local.contraction_modulus();
  SolveResult res;
  res.method = "ap-vi";
  ValueTables W = local.zero_tables();
  res.status = Status::iteration_limit;
  res.caps = global_caps(ops, options);
  double bound = INFINITY;
  while (res.iterations < res.caps.iterations && res.sweeps < res.caps.sweeps) {
    if (stopped(ops, options.stop)) { res.status = Status::interrupted; break; }
    const double residual = ops.optimal_cycle(W);
    ++res.iterations, ++res.sweeps;
    const CycleBound cb = certified_bound(gL, residual, ops.rounding_allowance(ops.max_abs(W)));
    bound = cb.bound;
    res.history.push_back({res.iterations, res.sweeps, 0, residual, bound, since(start)});
    if (options.progress && ops.rank() == 0)
      options.progress({"ap-vi", res.iterations, res.sweeps, residual, bound, since(start), 0});
    if (bound <= options.tolerance) { res.status = Status::converged; break; }
    if (cb.precision_limit) { res.status = Status::precision_limit; break; }
  }
  if (res.status == Status::interrupted) return res;
  if (res.status == Status::iteration_limit && res.sweeps >= res.caps.sweeps &&
      res.iterations < res.caps.iterations)
    res.status = Status::sweep_limit;
  res.evaluation_seconds = since(start);
  const auto t_imp = clock::now();
  PeriodicPolicy pi = local.initial_policy();
  for (std::uint32_t t = 0; t < L; ++t) ops.improve_phase(t, W, pi, 0.0, false);
  res.improvement_seconds = since(t_imp);
  res.converged = res.status == Status::converged;
  const std::vector<double> owned(W[0].begin(), W[0].begin() + ops.slice().count);
  res.error_bound = res.iterations == 0 ? certify(ops, W).bound : bound;
  finish(ops, owned, pi, res);
  res.seconds = since(start);
  return res;
}

}  // namespace apsolve::mpi
