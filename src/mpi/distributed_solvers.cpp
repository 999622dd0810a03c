// AP-PI and AP-VI on DistributedOperators: the serial solvers' loops (src/solvers/loops.hpp) on
// an engine whose reductions are global, so that all ranks run the same iterations and sweeps.
#include <stdexcept>

#include "apsolve/mpi/distributed.hpp"
#include "solvers/loops.hpp"

namespace apsolve::mpi {

namespace {

// The loops' engine: DistributedOperators' collective cycles and reductions. An interrupted
// solve returns at once (the tool writes nothing then).
class MpiEngine {
public:
  static constexpr bool kFinishInterrupted = false;
  explicit MpiEngine(const DistributedOperators& ops) : ops_(ops) {}

  const PhaseOperators& local() const { return ops_.local(); }
  std::uint32_t owned_states() const { return ops_.slice().count; }
  double max(double x) const { return ops_.max(x); }
  std::uint64_t sum(std::uint64_t x) const { return ops_.sum(x); }
  bool any(bool x) const { return ops_.any(x); }
  double max_abs(std::span<const double> v) const { return ops_.max_abs(v); }
  double max_abs(const ValueTables& W) const { return ops_.max_abs(W); }
  double rounding_allowance(double scale) const { return ops_.rounding_allowance(scale); }
  void select_rows(const PeriodicPolicy&, double) const {}  // the ranks sweep the model's rows
  ChangeRange evaluation_cycle(const PeriodicPolicy& pi, ValueTables& W) const { return ops_.evaluation_cycle(pi, W); }
  ChangeRange optimal_cycle(ValueTables& W) const { return ops_.optimal_cycle(W); }
  SweepStats improve_phase(std::uint32_t t, ValueTables& W, PeriodicPolicy& pi, double tie, bool keep_incumbent) const {
    return ops_.improve_phase(t, W, pi, tie, keep_incumbent);
  }
  SweepStats improve_optimal_phase(std::uint32_t t, ValueTables& W, PeriodicPolicy& pi, double tie) const {
    return ops_.improve_optimal_phase(t, W, pi, tie);
  }
  bool settle_elimination(double threshold) const { return ops_.settle_elimination(threshold); }
  bool reports() const { return ops_.rank() == 0; }

private:
  const DistributedOperators& ops_;
};
static_assert(loops::Engine<MpiEngine>);

// Every rank must run under the same caps and evaluation: both come from global figures.
SolveCaps global_caps(const DistributedOperators& ops, const SolveOptions& options) {
  const Model& m = ops.slice().local;
  double reward = 0.0;
  for (double r : m.reward) reward = std::max(reward, std::abs(r));
  return solve_caps(default_caps(m.discount, m.period(), ops.max(reward), options.limits.tolerance), options.limits);
}

double global_row_length(const DistributedOperators& ops) {
  const TransitionMatrix& P = ops.slice().local.transitions;
  const double rows = double(ops.sum(P.num_rows()));
  return rows > 0 ? double(ops.sum(P.nnz())) / rows : 1.0;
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
  if (options.initial_policy_seed)
    throw std::invalid_argument("apsolve-mpi's AP-PI starts from the lowest-index policy; it takes no initial-policy seed");
  const auto start = loops::clock::now();
  const PhaseOperators& local = ops.local();
  if (options.elimination) ops.enable_elimination();
  MpiEngine engine(ops);
  SolveResult res;
  res.method = "ap-pi";
  PeriodicPolicy pi = local.layout().initial_policy();
  local.layout().make_available(local.model(), pi);  // pi^0 takes available actions only (as ap_pi.cpp)
  ValueTables W = local.layout().zero_tables();
  res.caps = global_caps(ops, options);
  // The MatShell system is matrix-free: only the contraction rule decides, not memory.
  res.evaluation = options.evaluation == Evaluation::automatic
                       ? choose_evaluation(local.model().discount, local.period(), global_row_length(ops))
                       : EvaluationChoice{options.evaluation, "requested"};
  const Certificate cert = loops::ap_pi(engine, options, pi, W, res, start,
                                        [&](const PeriodicPolicy& p, ValueTables& tables, double target, std::uint64_t budget) {
    return loops::evaluate(engine, res.evaluation, p, tables, target, budget, options.limits.stop,
                           [&](const PeriodicPolicy& q, ValueTables& t, double tol) { ops.krylov_solve(q, t, tol); });
  });
  if (res.outcome.status == Status::interrupted) return res;
  finish(ops, cert.values, pi, res);
  res.outcome.seconds = loops::since(start);
  return res;
}

SolveResult solve_ap_vi(const DistributedOperators& ops, const SolveOptions& options) {
  check_ap_vi_options(options);
  const auto start = loops::clock::now();
  MpiEngine engine(ops);
  SolveResult res;
  res.method = "ap-vi";
  ValueTables W = ops.local().layout().zero_tables();
  res.caps = global_caps(ops, options);
  PeriodicPolicy pi;
  const std::vector<double> owned = loops::ap_vi(engine, options, pi, W, res, start);
  if (res.outcome.status == Status::interrupted) return res;
  finish(ops, owned, pi, res);
  res.outcome.seconds = loops::since(start);
  return res;
}

}  // namespace apsolve::mpi
