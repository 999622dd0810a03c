// Policy evaluation for an L-periodic policy: cyclic sweeps (Corollary 1), a direct sparse
// solve of the L-cyclic linear system (UMFPACK) and a Krylov solve (Eigen BiCGSTAB).
#include <umfpack.h>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "apsolve/backup.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/solvers.hpp"
#include "solvers/loops.hpp"
#include "solvers/serial_engine.hpp"

namespace apsolve {

const char* to_string(Evaluation e) {
  switch (e) {
    case Evaluation::automatic: return "auto";
    case Evaluation::sweeps: return "sweeps";
    case Evaluation::direct: return "direct";
    case Evaluation::krylov: return "krylov";
  }
  return "?";
}

std::optional<Evaluation> parse_evaluation(const std::string& name) {
  if (name == "auto") return Evaluation::automatic;
  if (name == "sweeps") return Evaluation::sweeps;
  if (name == "direct") return Evaluation::direct;
  if (name == "krylov") return Evaluation::krylov;
  return std::nullopt;
}

const char* to_string(Status s) {
  switch (s) {
    case Status::converged: return "converged";
    case Status::iteration_limit: return "iteration limit reached";
    case Status::sweep_limit: return "evaluation sweep limit reached";
    case Status::interrupted: return "interrupted";
    case Status::precision_limit: return "tolerance below certifiable precision";
  }
  return "?";
}

std::uint64_t value_table_bytes(const Model& model) {
  std::uint64_t entries = 0;
  for (std::uint32_t t = 0; t < model.period(); ++t)
    entries = add_sat(entries, mul_sat(model.num_states(), model.schedule.fixed_count(t)));
  return mul_sat(entries, 8 + 4);  // one double value and one policy entry each
}

namespace {

// About a minute of factorisation on this class of machine; beyond it sweeps win anyway.
constexpr double kDirectFlopLimit = 2e11;

std::uint64_t system_size(const Model& model, std::vector<std::uint64_t>* offsets) {
  std::uint64_t n = 0;
  for (std::uint32_t t = 0; t < model.period(); ++t) {
    if (offsets) offsets->push_back(n);
    n += std::uint64_t{model.num_states()} * model.schedule.fixed_count(t);
  }
  return n;
}

std::uint64_t system_nnz(const Model& model) {
  // Each unknown (t, s, x) has one row of P plus the diagonal; bounded by the longest row.
  std::uint64_t longest = 0;
  const TransitionMatrix& P = model.transitions;
  for (std::uint64_t r = 0; r < P.num_rows(); ++r)
    longest = std::max(longest, P.row_start[r + 1] - P.row_start[r]);
  return mul_sat(system_size(model, nullptr), longest + 1);
}

// (I - gamma M) in CSR for the unknowns W_t[s * X_t + x], stacked phase after phase:
// W_t[s,x] - gamma sum_s' P(s'|s,a) W_{t+1}[s', fixed_{t+1}(a)] = R(s,a), a = pi_t(x, s).
// Rows come out sorted and duplicate-free (UMFPACK needs both): successor columns map
// monotonically, and the diagonal is merged in place (a self-loop when L = 1).
struct CyclicSystem {
  std::uint64_t n = 0;
  std::vector<SuiteSparse_long> start, index;
  std::vector<double> val, rhs;
  std::vector<std::uint64_t> offset;
};

CyclicSystem build_system(const PhaseOperators& ops, const PeriodicPolicy& pi) {
  const Model& m = ops.model();
  CyclicSystem sys;
  for (const auto& table : pi.actions) sys.offset.push_back(sys.n), sys.n += table.size();
  const std::uint64_t A = m.num_actions();
  const TransitionMatrix& P = m.transitions;
  sys.rhs.resize(sys.n);
  sys.start.assign(sys.n + 1, 0);
  std::uint64_t nnz = 0;
  for (std::uint32_t t = 0; t < m.period(); ++t)
    for (std::uint64_t k = 0, X = ops.fixed_count(t); k < pi.actions[t].size(); ++k) {
      const std::uint64_t r = (k / X) * A + pi.actions[t][k];
      nnz += 1 + P.row_start[r + 1] - P.row_start[r];
    }
  sys.index.reserve(nnz);
  sys.val.reserve(nnz);
  for (std::uint32_t t = 0; t < m.period(); ++t) {
    const std::uint32_t u = ops.next_phase(t), X = ops.fixed_count(t);
    const PhaseTables& next = ops.phase_tables(u);
    for (std::uint64_t s = 0; s < m.num_states(); ++s)
      for (std::uint32_t x = 0; x < X; ++x) {
        const std::uint64_t i = sys.offset[t] + s * X + x;
        const std::uint32_t a = pi.actions[t][s * X + x];
        const std::uint64_t r = s * A + a;
        sys.rhs[i] = m.reward[r];
        bool diagonal = false;
        for (std::uint64_t j = P.row_start[r]; j < P.row_start[r + 1]; ++j) {
          const auto c = static_cast<SuiteSparse_long>(sys.offset[u] + std::uint64_t{P.column[j]} * next.fixed_count + next.fixed_of[a]);
          double v = -m.discount * P.value[j];
          if (!diagonal && c >= SuiteSparse_long(i)) {
            diagonal = true;
            if (c == SuiteSparse_long(i)) v += 1.0;
            else sys.index.push_back(SuiteSparse_long(i)), sys.val.push_back(1.0);
          }
          sys.index.push_back(c), sys.val.push_back(v);
        }
        if (!diagonal) sys.index.push_back(SuiteSparse_long(i)), sys.val.push_back(1.0);
        sys.start[i + 1] = SuiteSparse_long(sys.index.size());
      }
  }
  return sys;
}

void scatter(const CyclicSystem& sys, const double* x, ValueTables& W) {
  for (std::size_t t = 0; t < W.size(); ++t)
    std::copy(x + sys.offset[t], x + sys.offset[t] + W[t].size(), W[t].begin());
}

void solve_direct(const PhaseOperators& ops, const PeriodicPolicy& pi, ValueTables& W,
                  std::uint64_t memory_limit) {
  CyclicSystem sys = build_system(ops, pi);
  const auto n = static_cast<SuiteSparse_long>(sys.n);
  std::vector<double> x(sys.n);
  // UMFPACK takes CSC: transpose the CSR by a counting pass (factorising A^T instead would
  // order the columns differently and fill in several times more on these systems).
  const std::size_t nz = sys.val.size();
  std::vector<SuiteSparse_long> col_start(sys.n + 1, 0), row_index(nz);
  std::vector<double> col_value(nz);
  for (std::size_t k = 0; k < nz; ++k) ++col_start[sys.index[k] + 1];
  for (std::uint64_t c = 0; c < sys.n; ++c) col_start[c + 1] += col_start[c];
  {
    std::vector<SuiteSparse_long> next(col_start.begin(), col_start.end() - 1);
    for (std::uint64_t r = 0; r < sys.n; ++r)
      for (SuiteSparse_long k = sys.start[r]; k < sys.start[r + 1]; ++k) {
        const SuiteSparse_long dst = next[sys.index[k]]++;
        row_index[dst] = SuiteSparse_long(r), col_value[dst] = sys.val[k];
      }
  }
  sys.index = {}, sys.val = {};
  const SuiteSparse_long *Ap = col_start.data(), *Ai = row_index.data();
  const double* Ax = col_value.data();
  SuiteSparse_long st = UMFPACK_OK;
  double control[UMFPACK_CONTROL], info[UMFPACK_INFO];
  umfpack_dl_defaults(control);
  void *symbolic = nullptr, *numeric = nullptr;
  st = umfpack_dl_symbolic(n, n, Ap, Ai, Ax, &symbolic, control, info);
  // The symbolic analysis predicts the factorisation's peak memory: refuse before fill-in
  // (cyclic systems of well-mixing chains fill in badly) rather than exhaust the machine.
  if (st == UMFPACK_OK) {
    const double peak = info[UMFPACK_PEAK_MEMORY_ESTIMATE] * info[UMFPACK_SIZE_OF_UNIT];
    const double flops = info[UMFPACK_FLOPS_ESTIMATE];
    if (flops > kDirectFlopLimit) {
      umfpack_dl_free_symbolic(&symbolic);
      throw ResourceError(fmt::format(
          "the direct (UMFPACK) evaluation of {} unknowns would need {:.2g} floating-point "
          "operations and {} (limit {:.0g} operations); use --evaluation sweeps or krylov",
          sys.n, flops, format_bytes(static_cast<std::uint64_t>(peak)), kDirectFlopLimit));
    }
    if (peak > double(memory_limit)) {
      umfpack_dl_free_symbolic(&symbolic);
      throw ResourceError(fmt::format("the direct (UMFPACK) evaluation of {} unknowns", sys.n),
                          static_cast<std::uint64_t>(peak), memory_limit);
    }
  }
  if (st == UMFPACK_OK)
    st = umfpack_dl_numeric(Ap, Ai, Ax, symbolic, &numeric, control, info);
  if (symbolic) umfpack_dl_free_symbolic(&symbolic);
  if (st == UMFPACK_OK)
    st = umfpack_dl_solve(UMFPACK_A, Ap, Ai, Ax, x.data(), sys.rhs.data(),
                          numeric, control, info);
  if (numeric) umfpack_dl_free_numeric(&numeric);
  if (st == UMFPACK_ERROR_out_of_memory)
    throw ResourceError("the direct (UMFPACK) evaluation", static_cast<std::uint64_t>(info[UMFPACK_PEAK_MEMORY] * info[UMFPACK_SIZE_OF_UNIT]), memory_limit);
  if (st != UMFPACK_OK && st != UMFPACK_WARNING_singular_matrix)
    throw std::runtime_error(fmt::format("UMFPACK failed with status {}", st));
  scatter(sys, x.data(), W);
}

void solve_krylov(const PhaseOperators& ops, const PeriodicPolicy& pi, ValueTables& W,
                  double target) {
  CyclicSystem sys = build_system(ops, pi);
  using Matrix = Eigen::SparseMatrix<double, Eigen::RowMajor, SuiteSparse_long>;
  const auto n = static_cast<SuiteSparse_long>(sys.n);
  // One copy of the CSR arrays into Eigen's own storage (its solvers do not take a Map).
  const Matrix M = Eigen::Map<Matrix>(n, n, SuiteSparse_long(sys.val.size()), sys.start.data(),
                                      sys.index.data(), sys.val.data());
  sys.index = {}, sys.val = {};
  Eigen::VectorXd b = Eigen::Map<const Eigen::VectorXd>(sys.rhs.data(), sys.rhs.size());
  Eigen::VectorXd guess(sys.n);
  for (std::size_t t = 0; t < W.size(); ++t)
    std::copy(W[t].begin(), W[t].end(), guess.data() + sys.offset[t]);
  Eigen::BiCGSTAB<Matrix> solver;
  // ||W - W^pi||_inf <= ||r||_inf / (1 - gamma) <= tol ||b||_2 / (1 - gamma): ask for what
  // the target needs (inexact PI starts loose), never below where BiCGSTAB stagnates; the
  // certifying sweeps polish the last digits.
  const double bnorm = std::max(b.norm(), 1e-300);
  solver.setTolerance(std::clamp(target * (1.0 - ops.model().discount) / bnorm, 1e-12, 1e-2));
  solver.setMaxIterations(1000);
  solver.compute(M);
  Eigen::VectorXd x = solver.solveWithGuess(b, guess);
  // A stalled BiCGSTAB still leaves a usable warm start; the certifying sweeps finish the job.
  if (x.allFinite()) scatter(sys, x.data(), W);
}

}  // namespace

std::uint64_t linear_system_bytes(const Model& model, Evaluation method) {
  return mul_sat(system_nnz(model), method == Evaluation::direct ? 64 : 48);
}

EvaluationStep evaluate_in_place(const PhaseOperators& ops, const PeriodicPolicy& pi,
                                 ValueTables& W, Evaluation method, double tolerance,
                                 std::uint64_t sweep_budget, const std::atomic<bool>* stop,
                                 std::uint64_t memory_limit) {
  PhaseOperators::Workspace ws = ops.workspace();
  return evaluate_in_place(ops, pi, W, method, tolerance, sweep_budget, stop, memory_limit, ws);
}

EvaluationStep evaluate_in_place(const PhaseOperators& ops, const PeriodicPolicy& pi,
                                 ValueTables& W, Evaluation method, double tolerance,
                                 std::uint64_t sweep_budget, const std::atomic<bool>* stop,
                                 std::uint64_t memory_limit, PhaseOperators::Workspace& ws,
                                 const std::function<void(const EvaluationStep&)>& on_cycle) {
  const Model& m = ops.model();
  // O(entries), once per evaluation: the direct and Krylov systems read pi unchecked.
  check_policy(m.schedule, m.num_states(), pi);
  if (memory_limit == 0) memory_limit = default_memory_limit();
  if (method == Evaluation::automatic) method = choose_evaluation(m, memory_limit).method;
  if (method != Evaluation::sweeps) {
    check_memory("the linear system of the direct/Krylov evaluation",
                 linear_system_bytes(m, method), memory_limit);
    method == Evaluation::direct ? solve_direct(ops, pi, W, memory_limit) : solve_krylov(ops, pi, W, tolerance);
  }
  // From the second cycle on the sweeps stream a copy of the policy's rows (ws.selected),
  // where it fits in the memory limit beside the model and the tables.
  const std::uint64_t in_use = add_sat(m.bytes(), value_table_bytes(m));
  SerialEngine engine(ops, ws, memory_limit > in_use ? memory_limit - in_use : 0);
  return loops::sweep(engine, pi, W, tolerance, sweep_budget, stop, on_cycle);
}

EvaluationResult evaluate_policy(const Model& model, const PeriodicPolicy& policy,
                                 const EvaluationOptions& options) {
  check_policy(model.schedule, model.num_states(), policy);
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
  res.tables = ops.zero_tables();
  // Each cycle is the evaluation's outer iteration: the progress callback sees every one.
  const auto report = [&](const EvaluationStep& s) {
    limits.progress({"evaluation", 0, s.sweeps, s.residual, s.bound, loops::since(start), 0});
  };
  PhaseOperators::Workspace ws = ops.workspace();
  const EvaluationStep step = evaluate_in_place(
      ops, policy, res.tables, options.evaluation, limits.tolerance, solve_caps(model, limits).sweeps,
      limits.stop, limits.memory_bytes(), ws,
      limits.progress ? std::function<void(const EvaluationStep&)>(report) : nullptr);
  res.outcome.status = step.status;
  res.outcome.error_bound = step.bound;
  res.outcome.sweeps = step.sweeps;
  res.values = res.tables[0];
  for (std::uint32_t s = 0; s < model.num_states(); ++s) res.objective += model.initial[s] * res.values[s];
  res.outcome.seconds = loops::since(start);
  return res;
}

std::uint64_t solver_bytes(const Model& model, const Limits& limits) {
  return add_sat(value_table_bytes(model),
                 PhaseOperators::workspace_bytes(model, limits.threads ? limits.threads : 2));
}

}  // namespace apsolve
