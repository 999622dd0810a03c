// The Krylov evaluation: BiCGSTAB (Eigen) on the L-cyclic system, warm-started from the tables.
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <algorithm>

#include "solvers/evaluation/evaluation_paths.hpp"
#include "solvers/evaluation/linear_system.hpp"

namespace apsolve {

void solve_krylov(const PhaseOperators& ops, const PeriodicPolicy& pi, ValueTables& W, double target) {
  CyclicSystem sys = assemble_cyclic_system(ops, pi);
  ops.layout().check(W);
  using Matrix = Eigen::SparseMatrix<double, Eigen::RowMajor, SuiteSparse_long>;
  const auto n = static_cast<SuiteSparse_long>(sys.n);
  // One copy of the CSR arrays into Eigen's own storage (its solvers do not take a Map).
  const Matrix M = Eigen::Map<Matrix>(n, n, SuiteSparse_long(sys.val.size()), sys.start.data(),
                                      sys.index.data(), sys.val.data());
  sys.index = {}, sys.val = {};
  Eigen::VectorXd b = Eigen::Map<const Eigen::VectorXd>(sys.rhs.data(), sys.rhs.size());
  // The unknowns are the tables: the guess is read from, and the solution written to, W's storage.
  Eigen::Map<Eigen::VectorXd> w(W.flat().data(), n);
  Eigen::BiCGSTAB<Matrix> solver;
  // ||W - W^pi||_inf <= ||r||_inf / (1 - gamma) <= tol ||b||_2 / (1 - gamma): ask for what
  // the target needs (inexact PI starts loose), never below where BiCGSTAB stagnates; the
  // certifying sweeps polish the last digits.
  const double bnorm = std::max(b.norm(), 1e-300);
  solver.setTolerance(std::clamp(target * (1.0 - ops.model().discount) / bnorm, 1e-12, 1e-2));
  solver.setMaxIterations(1000);
  solver.compute(M);
  const Eigen::VectorXd x = solver.solveWithGuess(b, w);
  // A stalled BiCGSTAB still leaves a usable warm start; the certifying sweeps finish the job.
  if (x.allFinite()) w = x;
}

}  // namespace apsolve
