// Policy iteration on a quotient system (detail.hpp), for the unbounded reachability
// probabilities and expected rewards: value iteration needs about (expected steps to leave) x
// ln(1 / tolerance) sweeps, policy iteration a few linear solves (Eigen's BiCGSTAB, as the
// discounted Krylov evaluation). Its answer is certified, not trusted: with x ~ V^pi of the
// final policy and w ~ its expected steps to leave, lo = x - d w and hi = x + d w (d from
// the residual) are checked by one Gauss-Seidel sweep G of the iteration itself:
// G(hi) <= hi and G(lo) >= lo make them bounds of the optimum, since G is monotone and its
// iterates converge to the unique fixed point from any start (end components collapsed,
// probability-0 sets removed). A check that fails leaves the caller's interval iteration.
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <deque>

#include <omp.h>

#include "detail.hpp"

namespace apsolve::property_detail {

namespace {

using Matrix = Eigen::SparseMatrix<double, Eigen::RowMajor, std::int64_t>;

// I - P_pi over the classes, pi[c] the chosen candidate of class c, written straight into the
// compressed rows (no triplets: at 10^7 entries their sort and conversion cost more than the
// solves), each row's columns sorted, self-loops merged into the diagonal.
void leaving_matrix(const System& sys, const std::vector<std::uint64_t>& pi, Matrix& M) {
  const std::uint32_t C = sys.classes();
  std::uint64_t nnz = C;
  for (std::uint32_t c = 0; c < C; ++c)
    if (sys.class_start[c] != sys.class_start[c + 1]) nnz += sys.entry_start[pi[c] + 1] - sys.entry_start[pi[c]];
  M.resize(C, C);
  M.resizeNonZeros(static_cast<Eigen::Index>(nnz));
  std::int64_t* outer = M.outerIndexPtr();
  std::int64_t* inner = M.innerIndexPtr();
  double* value = M.valuePtr();
  std::int64_t k = 0;
  for (std::uint32_t c = 0; c < C; ++c) {
    outer[c] = k;
    const std::int64_t diagonal = k++;
    inner[diagonal] = c, value[diagonal] = 1.0;
    if (sys.class_start[c] == sys.class_start[c + 1]) continue;
    for (std::uint64_t j = sys.entry_start[pi[c]]; j < sys.entry_start[pi[c] + 1]; ++j) {
      if (sys.entry_class[j] == c) value[diagonal] -= sys.entry_p[j];
      else inner[k] = sys.entry_class[j], value[k++] = -sys.entry_p[j];
    }
    // Sort the row by column (rows are short: insertion sort, values alongside).
    for (std::int64_t a = diagonal + 1; a < k; ++a)
      for (std::int64_t b = a; b > diagonal && inner[b - 1] > inner[b]; --b)
        std::swap(inner[b - 1], inner[b]), std::swap(value[b - 1], value[b]);
  }
  outer[C] = k;
  M.data().resize(k);
}

// A proper policy: classes attracted backwards from the candidates that leave the system with
// positive probability (their entries sum below 1). False when some class is not attracted.
bool attractor_policy(const System& sys, std::vector<std::uint64_t>& pi) {
  const std::uint32_t C = sys.classes();
  std::vector<std::uint64_t> pred_start(C + 1, 0), pred_row;
  std::vector<std::uint32_t> row_class(sys.source_row.size());
  for (std::uint32_t c = 0; c < C; ++c)
    for (std::uint64_t r = sys.class_start[c]; r < sys.class_start[c + 1]; ++r) {
      row_class[r] = c;
      for (std::uint64_t j = sys.entry_start[r]; j < sys.entry_start[r + 1]; ++j) ++pred_start[sys.entry_class[j] + 1];
    }
  for (std::uint32_t c = 0; c < C; ++c) pred_start[c + 1] += pred_start[c];
  pred_row.resize(pred_start[C]);
  std::vector<std::uint64_t> fill(pred_start.begin(), pred_start.end() - 1);
  for (std::uint64_t r = 0; r < row_class.size(); ++r)
    for (std::uint64_t j = sys.entry_start[r]; j < sys.entry_start[r + 1]; ++j) pred_row[fill[sys.entry_class[j]]++] = r;
  Mask in(C, 0);
  std::deque<std::uint32_t> queue;
  for (std::uint32_t c = 0; c < C; ++c) {
    if (sys.class_start[c] == sys.class_start[c + 1]) { in[c] = 1, queue.push_back(c); continue; }
    for (std::uint64_t r = sys.class_start[c]; r < sys.class_start[c + 1] && !in[c]; ++r) {
      double stay = 0.0;
      for (std::uint64_t j = sys.entry_start[r]; j < sys.entry_start[r + 1]; ++j) stay += sys.entry_p[j];
      if (stay < 1.0 - 1e-12) pi[c] = r, in[c] = 1, queue.push_back(c);
    }
  }
  while (!queue.empty()) {
    const std::uint32_t d = queue.front();
    queue.pop_front();
    for (std::uint64_t k = pred_start[d]; k < pred_start[d + 1]; ++k) {
      const std::uint64_t r = pred_row[k];
      const std::uint32_t c = row_class[r];
      if (!in[c]) pi[c] = r, in[c] = 1, queue.push_back(c);
    }
  }
  return std::all_of(in.begin(), in.end(), [](char b) { return b != 0; });
}

double row_value(const System& sys, std::uint64_t r, const std::vector<double>& x) {
  double q = sys.constant_lo[r];
  for (std::uint64_t j = sys.entry_start[r]; j < sys.entry_start[r + 1]; ++j) q += sys.entry_p[j] * x[sys.entry_class[j]];
  return q;
}

}  // namespace

bool policy_iteration(const System& sys, bool maximise, double floor, const Limits& limits, Iteration& it) {
  const std::uint32_t C = sys.classes();
  if (C == 0 || sys.constant_lo != sys.constant_hi) return false;  // LRA's stay rows: interval iteration
  std::vector<std::uint64_t> pi(C, 0);
  for (std::uint32_t c = 0; c < C; ++c) pi[c] = sys.class_start[c];
  if (!attractor_policy(sys, pi)) return false;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(C), b(C), ones = Eigen::VectorXd::Ones(C);
  Eigen::BiCGSTAB<Matrix> solver;
  solver.setTolerance(1e-9);  // loose while the policy changes; the last solve is tightened
  solver.setMaxIterations(std::max<Eigen::Index>(1000, 20 * static_cast<Eigen::Index>(std::sqrt(double(C)))));
  Matrix M;
  std::vector<double> xv;
  const int threads = limits.threads ? static_cast<int>(limits.threads) : std::max(1, omp_get_max_threads());
  const std::uint64_t cap = std::min<std::uint64_t>(limits.max_iterations.value_or(1000), 1000);
  std::uint64_t improvements = 0;
  for (bool changed = true, tight = false; changed || !tight;) {
    if (limits.stop && limits.stop->load()) return false;
    if (!changed) tight = true, solver.setTolerance(1e-14);  // stable: solve it once more, tightly
    if (improvements++ >= cap) return false;
    for (std::uint32_t c = 0; c < C; ++c) b[c] = sys.class_start[c] == sys.class_start[c + 1] ? 0.0 : sys.constant_lo[pi[c]];
    if (changed) leaving_matrix(sys, pi, M), solver.compute(M);
    x = solver.solveWithGuess(b, x);
    if (!x.allFinite()) return false;  // not proper after all, or BiCGSTAB broke down
    xv.assign(x.data(), x.data() + C);
    changed = false;
    // Each class improves on its own (a Jacobi step over x): the classes split across threads.
#pragma omp parallel for if (threads > 1 && sys.entry_class.size() >= (1u << 18)) num_threads(threads) \
    schedule(static) reduction(|| : changed)
    for (std::uint32_t c = 0; c < C; ++c) {
      if (sys.class_start[c] == sys.class_start[c + 1]) continue;
      const double keep = row_value(sys, pi[c], xv), margin = 1e-12 * (1.0 + std::abs(keep));
      double top = keep;  // the current row stays unless another beats it by the margin
      for (std::uint64_t r = sys.class_start[c]; r < sys.class_start[c + 1]; ++r) {
        const double q = row_value(sys, r, xv);
        if (maximise ? q > std::max(top, keep + margin) : q < std::min(top, keep - margin)) pi[c] = r, top = q, changed = true;
      }
    }
  }
  // Certificate: w ~ expected steps to leave under pi, d from the residual of x. w need not be
  // exact (the sweep below checks the bounds it gives), so its solve is loose.
  solver.setTolerance(1e-6);
  Eigen::VectorXd w = solver.solveWithGuess(ones, ones);
  if (!w.allFinite()) return false;
  xv.assign(x.data(), x.data() + C);
  double residual = 0.0;
  for (std::uint32_t c = 0; c < C; ++c) {
    if (sys.class_start[c] == sys.class_start[c + 1]) continue;
    residual = std::max(residual, std::abs(row_value(sys, pi[c], xv) - xv[c]));
    w[c] = std::max(w[c], 1.0);
  }
  const double d = 2.0 * residual + 1e-15 * x.cwiseAbs().maxCoeff() + 1e-300;
  // The relative 1e-12 covers the rounding of the sweep that checks them (values >= 0).
  std::vector<double> lo(C), hi(C);
  for (std::uint32_t c = 0; c < C; ++c) {
    lo[c] = std::max(floor, (xv[c] - d * w[c]) * (1.0 - 1e-12));
    hi[c] = (xv[c] + d * w[c]) * (1.0 + 1e-12) + 1e-300;
  }
  std::vector<double> glo = lo, ghi = hi;
  std::vector<std::uint64_t> best(C, 0);
  sweep(sys, sys.constant_lo, maximise, glo, &best);
  sweep(sys, sys.constant_hi, maximise, ghi, nullptr);
  for (std::uint32_t c = 0; c < C; ++c)
    if (!(glo[c] >= lo[c]) || !(ghi[c] <= hi[c])) return false;  // not certified: iterate instead
  it.lo = std::move(glo), it.hi = std::move(ghi), it.best = std::move(best);
  it.sweeps += improvements + 1;
  return true;
}

}  // namespace apsolve::property_detail
