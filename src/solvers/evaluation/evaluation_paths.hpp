// The ways evaluate_in_place (evaluation.cpp) computes a policy's tables W^pi. The policy
// has passed the layout's check; each throws std::invalid_argument on tables of another layout.
#pragma once
#include <atomic>
#include <cstdint>
#include <functional>

#include "apsolve/operators.hpp"
#include "apsolve/solvers.hpp"

namespace apsolve {

// W <- the exact solution of the L-cyclic system by a sparse LU (UMFPACK, direct_solve.cpp);
// throws ResourceError when the factorisation's predicted peak exceeds memory_limit.
void solve_direct(const PhaseOperators& ops, const PeriodicPolicy& pi, ValueTables& W, std::uint64_t memory_limit);
// W <- BiCGSTAB (Eigen, krylov_solve.cpp) from W, to a residual tied to `target`; W is kept
// where the iteration diverged.
void solve_krylov(const PhaseOperators& ops, const PeriodicPolicy& pi, ValueTables& W, double target);
// The bytes a copy of the policy's rows (ws.selected) may take: the memory limit less the
// model, the tables and the linear system `choice` may build.
std::uint64_t row_copy_budget(const Model& m, const EvaluationChoice& choice, std::uint64_t memory_limit);
// The evaluation as `choice` says on the serial engine (serial_evaluation.cpp): solver loops'
// evaluate() with the two solves above as its linear-solve hook, ending with the sweeps
// (Corollary 1) that certify its bound.
EvaluationStep serial_evaluation(const PhaseOperators& ops, const PeriodicPolicy& pi, ValueTables& W,
                                 const EvaluationChoice& choice, double tolerance, std::uint64_t sweep_budget,
                                 const std::atomic<bool>* stop, std::uint64_t memory_limit,
                                 PhaseOperators::Workspace& ws,
                                 const std::function<void(const EvaluationStep&)>& on_cycle);

}  // namespace apsolve
