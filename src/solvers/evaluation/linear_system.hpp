// The L-cyclic linear system of a policy's evaluation (Corollary 1), (I - gamma M_pi) W = R_pi,
// that the direct and Krylov evaluations (solvers/evaluation/evaluation_paths.hpp) solve. Its unknowns are
// the value tables in their own storage (ValueTables::flat()), so both solves write the tables
// without a copy between layouts.
#pragma once
#include <SuiteSparse_config.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "apsolve/operators.hpp"

namespace apsolve {

// (I - gamma M) in CSR, row i = the unknown W_t[s * X_t + x] at flat() index layout.offset(t) +
// s * X_t + x: W_t[s,x] - gamma sum_s' P(s'|s,a) W_{t+1}[s', fixed_{t+1}(a)] = R(s,a),
// a = pi_t(x, s). Rows come out sorted and duplicate-free (UMFPACK needs both).
struct CyclicSystem {
  std::uint64_t n = 0;
  std::vector<SuiteSparse_long> start, index;
  std::vector<double> val, rhs;
};

// Throws std::invalid_argument when the operators' tables hold ghost columns (a distributed
// rank's) or their phase tables disagree with their layout. pi must have passed layout().check.
CyclicSystem assemble_cyclic_system(const PhaseOperators& ops, const PeriodicPolicy& pi);

// One UMFPACK LU of sys's n x n matrix (CSR rows sorted, duplicate-free; consumed; sys.rhs is
// not read), for as many right-hand sides as wanted. ResourceError naming `what` (plus `advice`
// for the operation count) when the predicted factorisation exceeds memory_limit or about a
// minute of work.
class SparseLu {
public:
  SparseLu(CyclicSystem& sys, std::uint64_t memory_limit, const std::string& what, const std::string& advice = "");
  ~SparseLu();
  SparseLu(const SparseLu&) = delete;
  SparseLu& operator=(const SparseLu&) = delete;
  // x <- A^-1 b (UMFPACK's iterative refinement included). False: A is singular (x untouched
  // or not a solution).
  bool solve(double* x, const double* b);

private:
  struct Factors;
  std::unique_ptr<Factors> f_;
};

// x <- A^-1 rhs by one SparseLu. False: singular.
bool solve_sparse_lu(CyclicSystem& sys, double* x, std::uint64_t memory_limit, const std::string& what,
                     const std::string& advice = "");

// Upper bound on the system's nonzeros: every unknown has one row of P plus the diagonal.
std::uint64_t cyclic_system_nnz(const Model& model);

}  // namespace apsolve
