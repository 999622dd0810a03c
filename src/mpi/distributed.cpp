#include "apsolve/mpi/distributed.hpp"

#include <petscksp.h>
#include <petscvec.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

#include "apsolve/errors.hpp"

namespace apsolve::mpi {

namespace {

void ok(PetscErrorCode e, const char* what) {
  if (e != 0) throw std::runtime_error(fmt::format("PETSc failed in {} (error {})", what, int(e)));
}

PetscInt petsc_int(std::uint64_t n, const char* what) {
  if (n > std::uint64_t(std::numeric_limits<PetscInt>::max()))
    throw ResourceError(fmt::format("{} has {} entries, over PETSc's {}-bit index range", what, n,
                                    8 * sizeof(PetscInt)));
  return static_cast<PetscInt>(n);
}

}  // namespace

std::optional<int> agree_on_failure(MPI_Comm comm, const std::optional<Failure>& mine) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  int candidate = mine ? rank : size, first = size;
  MPI_Allreduce(&candidate, &first, 1, MPI_INT, MPI_MIN, comm);
  if (first == size) return std::nullopt;
  int status = mine ? mine->status : 0;
  MPI_Bcast(&status, 1, MPI_INT, first, comm);
  // Rank 0 prints, so that the one message is where the user looks (mpirun's first rank).
  std::string message = rank == first ? mine->message : std::string();
  if (first != 0) {
    if (rank == first) MPI_Send(message.data(), int(message.size()), MPI_CHAR, 0, 0, comm);
    if (rank == 0) {
      MPI_Status st;
      int length = 0;
      MPI_Probe(first, 0, comm, &st);
      MPI_Get_count(&st, MPI_CHAR, &length);
      message.resize(std::size_t(length));
      MPI_Recv(message.data(), length, MPI_CHAR, first, 0, comm, MPI_STATUS_IGNORE);
    }
  }
  if (rank == 0) {
    fmt::print(stderr, "error: {}{}\n", size > 1 ? fmt::format("rank {}: ", first) : "", message);
    std::fflush(stderr);
  }
  return status;
}

RowRange row_range(MPI_Comm comm, std::uint32_t states) {
  PetscLayout map;
  ok(PetscLayoutCreate(comm, &map), "PetscLayoutCreate");
  ok(PetscLayoutSetLocalSize(map, PETSC_DECIDE), "PetscLayoutSetLocalSize");
  ok(PetscLayoutSetSize(map, petsc_int(states, "the state space")), "PetscLayoutSetSize");
  ok(PetscLayoutSetUp(map), "PetscLayoutSetUp");
  PetscInt first = 0, end = 0;
  ok(PetscLayoutGetRange(map, &first, &end), "PetscLayoutGetRange");
  ok(PetscLayoutDestroy(&map), "PetscLayoutDestroy");
  return {static_cast<std::uint32_t>(first), static_cast<std::uint32_t>(end - first)};
}

// Per phase t: the global Vec of W_t's owned rows, the sequential Vec of its ghost rows (both
// placed on a table's storage when used) and the scatter between them, planned once.
struct DistributedOperators::Petsc {
  std::vector<Vec> owned, ghost;
  std::vector<VecScatter> scatter;
  ~Petsc() {
    for (auto& v : owned) VecDestroy(&v);
    for (auto& v : ghost) VecDestroy(&v);
    for (auto& s : scatter) VecScatterDestroy(&s);
  }
};

DistributedOperators::DistributedOperators(MPI_Comm comm, RowSlice slice, std::uint32_t global_states,
                                           unsigned threads)
    : comm_(comm), slice_(std::move(slice)), global_states_(global_states),
      ops_(std::make_unique<PhaseOperators>(slice_.local, threads, slice_.columns())), ws_(ops_->workspace()),
      petsc_(std::make_unique<Petsc>()) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
  const std::uint32_t L = ops_->period();
  for (std::uint32_t t = 0; t < L; ++t)
    petsc_int(std::uint64_t{global_states_} * ops_->fixed_count(t), fmt::format("value table W_{}", t).c_str());
  const std::vector<PetscInt> ghosts(slice_.ghosts.begin(), slice_.ghosts.end());
  std::uint64_t doubles = 0;
  for (std::uint32_t t = 0; t < L; ++t) {
    const PetscInt X = static_cast<PetscInt>(ops_->fixed_count(t));
    Vec owned, ghost;
    IS from, to;
    VecScatter sc;
    ok(VecCreateMPIWithArray(comm_, 1, PetscInt(slice_.count) * X, PetscInt(global_states_) * X, nullptr, &owned), "VecCreateMPIWithArray");
    ok(VecCreateSeqWithArray(PETSC_COMM_SELF, 1, PetscInt(ghosts.size()) * X, nullptr, &ghost), "VecCreateSeqWithArray");
    ok(ISCreateBlock(PETSC_COMM_SELF, X, PetscInt(ghosts.size()), ghosts.data(), PETSC_COPY_VALUES, &from), "ISCreateBlock");
    ok(ISCreateStride(PETSC_COMM_SELF, PetscInt(ghosts.size()) * X, 0, 1, &to), "ISCreateStride");
    ok(VecScatterCreate(owned, from, ghost, to, &sc), "VecScatterCreate");
    ISDestroy(&from), ISDestroy(&to);
    petsc_->owned.push_back(owned), petsc_->ghost.push_back(ghost), petsc_->scatter.push_back(sc);
    doubles += ghosts.size() * std::uint64_t(X);
  }
  stats_.ghost_states = sum(std::uint64_t{slice_.ghosts.size()});
  stats_.bytes_per_cycle = 8 * sum(doubles);
  const std::uint64_t nnz = sum(slice_.local.transitions.nnz());
  stats_.ghost_fraction = nnz ? double(sum(slice_.ghost_entries)) / double(nnz) : 0.0;
  // PhaseOperators' allowance is K (R + scale) with K and R from the longest row and the largest
  // reward; the whole model's are the maxima over the slices.
  const double a0 = ops_->rounding_allowance(0.0), k = ops_->rounding_allowance(1.0) - a0;
  allowance_k_ = max(k);
  allowance_r_ = max(k > 0 ? a0 / k : 0.0);
}

DistributedOperators::~DistributedOperators() = default;

void DistributedOperators::exchange(std::uint32_t t, std::span<double> table) const {
  Vec owned = petsc_->owned[t], ghost = petsc_->ghost[t];
  const std::uint64_t X = ops_->fixed_count(t);
  ok(VecPlaceArray(owned, table.data()), "VecPlaceArray");
  ok(VecPlaceArray(ghost, table.data() + std::uint64_t{slice_.count} * X), "VecPlaceArray");
  ok(VecScatterBegin(petsc_->scatter[t], owned, ghost, INSERT_VALUES, SCATTER_FORWARD), "VecScatterBegin");
  ok(VecScatterEnd(petsc_->scatter[t], owned, ghost, INSERT_VALUES, SCATTER_FORWARD), "VecScatterEnd");
  ok(VecResetArray(owned), "VecResetArray");
  ok(VecResetArray(ghost), "VecResetArray");
}

double DistributedOperators::max(double local) const {
  double g = 0.0;
  MPI_Allreduce(&local, &g, 1, MPI_DOUBLE, MPI_MAX, comm_);
  return g;
}

std::uint64_t DistributedOperators::sum(std::uint64_t local) const {
  std::uint64_t g = 0;
  MPI_Allreduce(&local, &g, 1, MPI_UINT64_T, MPI_SUM, comm_);
  return g;
}

bool DistributedOperators::any(bool local) const {
  int l = local ? 1 : 0, g = 0;
  MPI_Allreduce(&l, &g, 1, MPI_INT, MPI_LOR, comm_);
  return g != 0;
}

double DistributedOperators::max_abs(std::span<const double> table) const {
  const std::uint64_t per_state = slice_.columns() ? table.size() / slice_.columns() : 0;
  double m = 0.0;
  for (std::uint64_t i = 0, n = std::uint64_t{slice_.count} * per_state; i < n; ++i) m = std::max(m, std::abs(table[i]));
  return max(m);
}

double DistributedOperators::max_abs(const ValueTables& W) const {
  double m = 0.0;
  for (std::uint32_t t = 0; t < W.size(); ++t)
    for (std::uint64_t i = 0, n = std::uint64_t{slice_.count} * ops_->fixed_count(t); i < n; ++i)
      m = std::max(m, std::abs(W[t][i]));
  return max(m);
}

double DistributedOperators::rounding_allowance(double scale) const {
  return allowance_k_ * (allowance_r_ + scale);
}

SweepStats DistributedOperators::evaluate_phase(std::uint32_t t, const PeriodicPolicy& pi, ValueTables& W) const {
  exchange(ops_->next_phase(t), W[ops_->next_phase(t)]);
  SweepStats st = ops_->evaluate_phase(t, pi, W, ws_);
  st.change = range(st.change);
  return st;
}

SweepStats DistributedOperators::optimal_phase(std::uint32_t t, ValueTables& W) const {
  exchange(ops_->next_phase(t), W[ops_->next_phase(t)]);
  SweepStats st = ops_->optimal_phase(t, W, ws_);
  st.change = range(st.change);
  return st;
}

SweepStats DistributedOperators::improve_phase(std::uint32_t t, ValueTables& W, PeriodicPolicy& pi,
                                               double tie, bool keep_incumbent) const {
  exchange(ops_->next_phase(t), W[ops_->next_phase(t)]);
  SweepStats st = ops_->improve_phase(t, W, pi, tie, keep_incumbent, ws_);
  st.change = range(st.change);
  st.changed = sum(st.changed);
  st.max_gain = max(st.max_gain);
  return st;
}

SweepStats DistributedOperators::improve_optimal_phase(std::uint32_t t, ValueTables& W, PeriodicPolicy& pi,
                                                       double tie) const {
  exchange(ops_->next_phase(t), W[ops_->next_phase(t)]);
  SweepStats st = ops_->improve_optimal_phase(t, W, pi, tie, ws_);
  st.change = range(st.change);
  st.changed = sum(st.changed);
  st.max_gain = max(st.max_gain);
  return st;
}

void DistributedOperators::enable_elimination() const { ops_->enable_elimination(ws_); }

bool DistributedOperators::settle_elimination(double threshold) const {
  return any(ops_->settle_elimination(ws_, threshold));
}

ChangeRange DistributedOperators::range(const ChangeRange& local) const {
  return ChangeRange{-max(-local.low), max(local.high)};
}

ChangeRange DistributedOperators::evaluation_cycle(const PeriodicPolicy& pi, ValueTables& W) const {
  ChangeRange change;
  for (std::uint32_t t = ops_->period(); t-- > 0;) {
    exchange(ops_->next_phase(t), W[ops_->next_phase(t)]);
    change = ops_->evaluate_phase(t, pi, W, ws_).change;
  }
  return range(change);  // the cycle's change is phase 0's
}

ChangeRange DistributedOperators::optimal_cycle(ValueTables& W) const {
  ChangeRange change;
  for (std::uint32_t t = ops_->period(); t-- > 0;) {
    exchange(ops_->next_phase(t), W[ops_->next_phase(t)]);
    change = ops_->optimal_phase(t, W, ws_).change;
  }
  return range(change);
}

namespace {

// The MatShell's operator.
struct ShellContext {
  const DistributedOperators::LinearMap* apply;
};

PetscErrorCode shell_mult(Mat A, Vec x, Vec y) {
  ShellContext* c = nullptr;
  PetscCall(MatShellGetContext(A, &c));
  const PetscScalar* xa;
  PetscScalar* ya;
  PetscCall(VecGetArrayRead(x, &xa));
  PetscCall(VecGetArray(y, &ya));
  (*c->apply)(xa, ya);
  PetscCall(VecRestoreArray(y, &ya));
  PetscCall(VecRestoreArrayRead(x, &xa));
  return 0;
}

// ||v||_2 over the ranks, as PETSc's VecNorm computes it.
double norm2(MPI_Comm comm, std::span<const double> v) {
  const std::uint64_t n = v.size();
  std::uint64_t N = 0;
  MPI_Allreduce(&n, &N, 1, MPI_UINT64_T, MPI_SUM, comm);
  Vec w;
  ok(VecCreateMPIWithArray(comm, 1, PetscInt(n), PetscInt(N), v.data(), &w), "VecCreateMPIWithArray");
  PetscReal norm = 0;
  ok(VecNorm(w, NORM_2, &norm), "VecNorm");
  VecDestroy(&w);
  return norm;
}

}  // namespace

DistributedOperators::KrylovRun DistributedOperators::krylov(const LinearMap& apply, std::span<const double> diagonal,
                                                             std::span<double> b, std::span<double> x, double rtol,
                                                             std::uint64_t max_iterations) const {
  const std::uint64_t n = b.size(), N = sum(n);
  petsc_int(N, "the Krylov solve's system");
  // Jacobi on the right, by hand: A D^-1 y = b, x = D^-1 y, so that KSP measures the true
  // residual (as Eigen's BiCGSTAB does) and no PC object is set up.
  std::vector<double> scaled;
  const LinearMap right = [&](const double* y, double* out) {
    for (std::uint64_t i = 0; i < n; ++i) scaled[i] = y[i] / diagonal[i];
    apply(scaled.data(), out);
  };
  if (!diagonal.empty()) {
    scaled.resize(n);
    for (std::uint64_t i = 0; i < n; ++i) x[i] *= diagonal[i];
  }
  ShellContext c{diagonal.empty() ? &apply : &right};
  Mat A;
  Vec bv, xv;
  KSP ksp;
  PC pc;
  ok(MatCreateShell(comm_, PetscInt(n), PetscInt(n), PetscInt(N), PetscInt(N), &c, &A), "MatCreateShell");
  ok(MatShellSetOperation(A, MATOP_MULT, reinterpret_cast<void (*)(void)>(shell_mult)), "MatShellSetOperation");
  ok(VecCreateMPIWithArray(comm_, 1, PetscInt(n), PetscInt(N), b.data(), &bv), "VecCreateMPIWithArray");
  ok(VecCreateMPIWithArray(comm_, 1, PetscInt(n), PetscInt(N), x.data(), &xv), "VecCreateMPIWithArray");
  ok(KSPCreate(comm_, &ksp), "KSPCreate");
  ok(KSPSetOperators(ksp, A, A), "KSPSetOperators");
  ok(KSPSetType(ksp, KSPBCGS), "KSPSetType");
  ok(KSPGetPC(ksp, &pc), "KSPGetPC");
  ok(PCSetType(pc, PCNONE), "PCSetType");
  ok(KSPSetTolerances(ksp, rtol, 0.0, PETSC_DEFAULT, PetscInt(max_iterations)), "KSPSetTolerances");
  ok(KSPSetInitialGuessNonzero(ksp, PETSC_TRUE), "KSPSetInitialGuessNonzero");
  ok(KSPSolve(ksp, bv, xv), "KSPSolve");
  PetscInt its = 0;
  KSPConvergedReason reason;
  PetscReal rnorm = 0, bnorm = 0;
  ok(KSPGetIterationNumber(ksp, &its), "KSPGetIterationNumber");
  ok(KSPGetConvergedReason(ksp, &reason), "KSPGetConvergedReason");
  ok(KSPGetResidualNorm(ksp, &rnorm), "KSPGetResidualNorm");
  ok(VecNorm(bv, NORM_2, &bnorm), "VecNorm");
  KSPDestroy(&ksp), MatDestroy(&A), VecDestroy(&bv), VecDestroy(&xv);
  for (std::uint64_t i = 0; i < n && !diagonal.empty(); ++i) x[i] /= diagonal[i];
  bool finite = true;
  for (double v : x) finite = finite && std::isfinite(v);
  KrylovRun run;
  run.iterations = std::uint64_t(its);
  run.finite = !any(!finite);
  run.converged = reason > 0;
  run.relative_residual = bnorm > 0 ? rnorm / bnorm : rnorm;
  return run;
}

std::uint64_t DistributedOperators::krylov_solve(const PeriodicPolicy& pi, ValueTables& W, double target) const {
  const std::uint32_t L = ops_->period();
  ValueTables T = ops_->layout().zero_tables();
  std::vector<std::uint64_t> offset, length;
  std::uint64_t n = 0;
  for (std::uint32_t t = 0; t < L; ++t) {
    offset.push_back(n);
    length.push_back(std::uint64_t{slice_.count} * ops_->fixed_count(t));
    n += length.back();
  }
  // R_t = T_t^pi 0, phase by phase on zero tables.
  std::vector<double> rhs(n), x(n), saved0;
  for (std::uint32_t t = 0; t < L; ++t) {
    ops_->evaluate_phase(t, pi, T);
    std::copy(T[t].begin(), T[t].begin() + length[t], rhs.begin() + offset[t]);
    std::fill(T[t].begin(), T[t].end(), 0.0);
  }
  // y = (I - gamma M_pi) x over the stacked owned rows of W_0 .. W_{L-1}: one Jacobi application
  // of the phases' evaluation backups (T_t^pi x_{t+1} = R_t + gamma M_t x_{t+1}).
  const LinearMap apply = [&](const double* xa, double* ya) {
    for (std::uint32_t t = 0; t < L; ++t) std::copy(xa + offset[t], xa + offset[t] + length[t], T[t].begin());
    saved0.assign(T[0].begin(), T[0].end());
    // Ascending phases read x_{t+1} before it is overwritten; the last one reads the saved x_0.
    for (std::uint32_t t = 0; t < L; ++t) {
      const bool wrap = L > 1 && ops_->next_phase(t) == 0;
      if (wrap) std::swap_ranges(T[0].begin(), T[0].end(), saved0.begin());
      exchange(ops_->next_phase(t), T[ops_->next_phase(t)]);
      ops_->evaluate_phase(t, pi, T);
      if (wrap) std::swap_ranges(T[0].begin(), T[0].end(), saved0.begin());
    }
    for (std::uint32_t t = 0; t < L; ++t)
      for (std::uint64_t i = 0; i < length[t]; ++i) {
        const std::uint64_t k = offset[t] + i;
        ya[k] = xa[k] - (T[t][i] - rhs[k]);
      }
  };
  for (std::uint32_t t = 0; t < L; ++t) std::copy(W[t].begin(), W[t].begin() + length[t], x.begin() + offset[t]);
  const double bnorm = norm2(comm_, rhs);
  // As the serial Krylov evaluation: ||W - W^pi||_inf <= ||r|| / (1 - gamma); the certifying
  // sweeps that follow polish the last digits.
  const double rtol = std::clamp(target * (1.0 - slice_.local.discount) / std::max<double>(bnorm, 1e-300), 1e-12, 1e-2);
  const KrylovRun run = krylov(apply, {}, rhs, x, rtol, 1000);
  // A stalled solve still leaves a usable warm start, unless it diverged somewhere.
  if (run.finite)
    for (std::uint32_t t = 0; t < L; ++t) std::copy(x.begin() + offset[t], x.begin() + offset[t] + length[t], W[t].begin());
  return run.iterations;
}

namespace {
template <class T>
std::vector<T> gather_rows(MPI_Comm comm, int rank, int size, const std::vector<T>& table,
                           std::uint64_t owned, MPI_Datatype type) {
  const int mine = static_cast<int>(owned);
  std::vector<int> counts(size), displs(size);
  MPI_Gather(&mine, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm);
  std::vector<T> out;
  if (rank == 0) {
    std::uint64_t total = 0;
    for (int k = 0; k < size; ++k) displs[k] = static_cast<int>(total), total += counts[k];
    out.resize(total);
  }
  MPI_Gatherv(table.data(), mine, type, out.data(), counts.data(), displs.data(), type, 0, comm);
  return out;
}
}  // namespace

std::vector<double> DistributedOperators::gather(const std::vector<double>& table, std::uint32_t per_state) const {
  return gather_rows(comm_, rank_, size_, table, std::uint64_t{slice_.count} * per_state, MPI_DOUBLE);
}

std::vector<std::uint32_t> DistributedOperators::gather(const std::vector<std::uint32_t>& table,
                                                        std::uint32_t per_state) const {
  return gather_rows(comm_, rank_, size_, table, std::uint64_t{slice_.count} * per_state, MPI_UINT32_T);
}

}  // namespace apsolve::mpi
