// AP-PI and AP-VI over MPI with PETSc (docs/mpi.md). Each rank holds a RowSlice; its value
// tables hold the owned rows and the ghosts. Before a phase reads W_u, one VecScatter per phase
// (planned once) copies the ghosts' rows from their owners; the rows themselves are computed by
// the library's PhaseOperators on the slice. Convergence, ties and the certified bound are
// decided on global reductions, so every rank takes the same branch. The Krylov evaluation is
// PETSc's KSP (BiCGStab) on a MatShell of the L-cyclic system (I - gamma M) W = R.
#pragma once
#include <mpi.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "apsolve/mpi/partition.hpp"
#include "apsolve/operators.hpp"
#include "apsolve/properties.hpp"
#include "apsolve/solvers.hpp"

namespace apsolve::mpi {

// A failure on one rank before the collective solve (bad input, a slice over the memory limit):
// agree_on_failure() is collective; every rank learns whether any failed, the lowest failing
// rank's message goes to rank 0, which prints "error: [rank k: ]message" on stderr, and that
// rank's exit status becomes everyone's.
// Returns nullopt when no rank failed.
struct Failure {
  int status;
  std::string message;
};
std::optional<int> agree_on_failure(MPI_Comm comm, const std::optional<Failure>& mine);
// Thrown on every rank by a collective call whose agree_on_failure reported a failure (rank 0
// has printed the message); status is the exit status to return.
class ReportedFailure : public std::exception {
public:
  explicit ReportedFailure(int status) : status_(status) {}
  int status() const noexcept { return status_; }
  const char* what() const noexcept override { return "a failure that rank 0 has reported"; }

private:
  int status_;
};

// PetscLayout's contiguous ownership ranges (PETSC_DECIDE) of `states` over `comm`.
RowRange row_range(MPI_Comm comm, std::uint32_t states);

struct ExchangeStats {
  std::uint64_t ghost_states = 0;     // over all ranks (a state counts once per rank needing it)
  std::uint64_t bytes_per_cycle = 0;  // doubles moved by the L ghost exchanges of one cycle, x8
  double ghost_fraction = 0.0;        // transition entries with a successor on another rank
};

class DistributedOperators {
public:
  // Collective. Needs PETSc initialised; `global_states` is |S| of the whole model.
  DistributedOperators(MPI_Comm comm, RowSlice slice, std::uint32_t global_states, unsigned threads);
  ~DistributedOperators();
  DistributedOperators(const DistributedOperators&) = delete;
  DistributedOperators& operator=(const DistributedOperators&) = delete;

  MPI_Comm comm() const { return comm_; }
  int rank() const { return rank_; }
  const RowSlice& slice() const { return slice_; }
  const PhaseOperators& local() const { return *ops_; }
  std::uint32_t global_states() const { return global_states_; }
  const ExchangeStats& exchange_stats() const { return stats_; }

  // The ghost rows of W_t from their owners (VecScatter of phase t).
  void exchange(std::uint32_t t, std::span<double> table) const;
  double max(double local) const;
  std::uint64_t sum(std::uint64_t local) const;
  bool any(bool local) const;
  double max_abs(std::span<const double> table) const;  // over owned rows of all ranks
  double max_abs(const ValueTables& W) const;
  double rounding_allowance(double scale) const;  // PhaseOperators' allowance for the whole model

  // Collective forms of the PhaseOperators calls; stats reduced over all ranks.
  SweepStats evaluate_phase(std::uint32_t t, const PeriodicPolicy& pi, ValueTables& W) const;
  SweepStats optimal_phase(std::uint32_t t, ValueTables& W) const;
  SweepStats improve_phase(std::uint32_t t, ValueTables& W, PeriodicPolicy& pi, double tie,
                           bool keep_incumbent = true) const;
  // improve_phase writing W_t <- the max (PhaseOperators::improve_optimal_phase): its ghosts
  // are exchanged first, as optimal_cycle's, so a pass over t = L-1 .. 0 is that cycle.
  SweepStats improve_optimal_phase(std::uint32_t t, ValueTables& W, PeriodicPolicy& pi, double tie) const;
  // Action elimination on this rank's rows (PhaseOperators'); the threshold is global.
  // settle_elimination returns whether any rank has an eliminated candidate.
  void enable_elimination() const;
  bool settle_elimination(double threshold) const;
  // One L-cycle; max |W_0 new - old| over all ranks.
  ChangeRange evaluation_cycle(const PeriodicPolicy& pi, ValueTables& W) const;
  ChangeRange optimal_cycle(ValueTables& W) const;
  ChangeRange range(const ChangeRange& local) const;  // over all ranks
  // KSP (BiCGStab, no preconditioner) on the MatShell of (I - gamma M_pi), warm-started from W,
  // to a residual tied to `target` as in the serial Krylov evaluation. Returns KSP iterations.
  std::uint64_t krylov_solve(const PeriodicPolicy& pi, ValueTables& W, double target) const;
  // The one KSP of the engine: BiCGStab on a MatShell y = A x over this rank's entries of b and
  // x (apply: collective, called by every rank together), unpreconditioned, or with a diagonal
  // (no zeros) Jacobi on the right; x in: the warm start, out: KSP's answer. Collective; finite
  // is agreed.
  using LinearMap = std::function<void(const double* x, double* y)>;
  struct KrylovRun {
    std::uint64_t iterations = 0;
    bool converged = false, finite = true;
    double relative_residual = 0.0;  // ||b - A x|| / ||b|| as KSP measured it
  };
  KrylovRun krylov(const LinearMap& apply, std::span<const double> diagonal, std::span<double> b, std::span<double> x,
                   double rtol, std::uint64_t max_iterations) const;

  // Rank 0 receives every rank's owned rows, in global order; others get an empty vector.
  std::vector<double> gather(const std::vector<double>& table, std::uint32_t per_state) const;
  std::vector<std::uint32_t> gather(const std::vector<std::uint32_t>& table, std::uint32_t per_state) const;

private:
  struct Petsc;
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  RowSlice slice_;
  std::uint32_t global_states_;
  std::unique_ptr<PhaseOperators> ops_;
  // The local sweeps' scratch: every call here is collective, so one solve at a time runs on it.
  mutable PhaseOperators::Workspace ws_;
  std::unique_ptr<Petsc> petsc_;
  ExchangeStats stats_;
  double allowance_k_ = 0.0, allowance_r_ = 0.0;
};

// AP-PI (Algorithm 1, the serial solver's inexact evaluation schedule) and AP-VI on the
// distributed operators. AP-PI refuses Evaluation::direct and an initial-policy seed, AP-VI
// what check_ap_vi_options names (std::invalid_argument). values and policy are gathered on
// rank 0 (in the slices' global numbering) and empty elsewhere; the scalars agree on every rank.
SolveResult solve_ap_pi(const DistributedOperators& ops, const SolveOptions& options);
SolveResult solve_ap_vi(const DistributedOperators& ops, const SolveOptions& options);

// Properties (src/mpi/distributed_properties.cpp, docs/mpi.md "Properties"): check_property,
// collective, on each rank's product nodes (its states' (t, s, x), with its ghost states' nodes
// filled by the value tables' exchange): bounded ones by the library's backward induction (one
// exchange per step), P[F], P[U] and R[F] by the probability-0/1 sets as fixpoints of sweeps (a
// global "changed" each pass), for Pmax (and Rmin's zero-reward ones) the end components of the
// undecided part gathered on every rank, for LRA those of the whole product's graph gathered on
// rank 0 and their gains by distributed relative value iteration (over the memory limit: exit
// 2), then (not LRA) policy iteration over the ranks with KSP solves and the serial certificate,
// and where that does not certify the library's interval iteration to a width <= the tolerance
// (R[F]: from the sound upper bound over all ranks). The bad input that check_property refuses serially (labels, P=?
// with choices, the memory limit) is agreed on and throws ReportedFailure on every rank. The
// result's per-state fields, step rules and policy are gathered on rank 0 (empty elsewhere); the
// product sizes on every rank. LRA leaves recurrent_classes, policy_gain and relative_values
// unset (the serial chain_bias is one UMFPACK solve). The horizon options are refused
// (std::invalid_argument).
PropertyResult check_property(const DistributedOperators& ops, const Property& prop, const PropertyOptions& options);

}  // namespace apsolve::mpi
