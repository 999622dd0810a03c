// Policy iteration on a quotient system (detail.hpp), for the unbounded reachability
// probabilities and expected rewards: value iteration needs about (expected steps to leave) x
// ln(1 / tolerance) sweeps, policy iteration a few linear solves (Eigen's BiCGSTAB, as the
// discounted Krylov evaluation). Its answer is certified, not trusted: with x ~ V^pi of the
// final policy and w ~ its expected steps to leave, lo = x - d w and hi = x + d w (d from
// the residual) are checked by one Gauss-Seidel sweep G of the iteration itself:
// G(hi) <= hi and G(lo) >= lo make them bounds of the optimum, since G is monotone and its
// iterates converge to the unique fixed point from any start (end components collapsed,
// probability-0 sets removed). Where BiCGSTAB breaks down or stalls (chains of 1e-12 exits make
// I - P condition 1e12 and more) or its answer does not certify, the same iteration runs again
// with each policy's system factorised by UMFPACK (SparseLu, the direct evaluation's), its
// answer checked by the same sweep. A check that fails leaves the caller's interval iteration.
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <deque>
#include <memory>
#include <span>
#include <utility>

#include <omp.h>

#include "apsolve/big_memory.hpp"
#include "apsolve/errors.hpp"
#include "detail.hpp"
#include "solvers/evaluation/linear_system.hpp"

namespace apsolve::property_detail {

namespace {

using Matrix = Eigen::SparseMatrix<double, Eigen::RowMajor, std::int64_t>;

// I - P_pi over the classes, pi[c] the chosen candidate of class c, written straight into the
// compressed rows (no triplets: at 10^7 entries their sort and conversion cost more than the
// solves), self-loops merged into the diagonal. The columns stay in the system's order, not
// sorted: BiCGSTAB and its diagonal preconditioner only take products and find the diagonal
// by a scan, which neither needs.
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
  }
  outer[C] = k;
  M.data().resize(k);
}

// A proper policy: classes attracted backwards from the candidates that leave the system with
// positive probability (an entry to a fixed node, from the graph: a sum of entries compared
// with 1 misses an exit of 1e-12). False when some class is not attracted.
// Forward passes in class order first (each takes a row into a class attracted before it, so
// the order of attraction makes the policy proper), which on well-mixed systems finish in a
// few passes without the predecessor lists; a system still growing after them (long chains)
// finishes by the backward search on those lists. Among a class's qualifying rows the forward
// passes take the best constant (least for a minimiser): a start nearer the optimum (on the
// 10^7-entry model of docs/benchmarks.md one policy step fewer).
bool attractor_policy(const System& sys, bool maximise, std::vector<std::uint64_t>& pi) {
  const std::uint32_t C = sys.classes();
  Mask in(C, 0);
  std::uint32_t count = 0;
  auto better = [&](std::uint64_t r, std::uint64_t than) {
    return maximise ? sys.constant_lo[r] > sys.constant_lo[than] : sys.constant_lo[r] < sys.constant_lo[than];
  };
  for (std::uint32_t c = 0; c < C; ++c) {
    if (sys.class_start[c] == sys.class_start[c + 1]) { in[c] = 1, ++count; continue; }
    for (std::uint64_t r = sys.class_start[c]; r < sys.class_start[c + 1]; ++r)
      if (sys.leaves[r] && (!in[c] || better(r, pi[c]))) pi[c] = r, in[c] = 1;
    count += in[c];
  }
  constexpr int kForwardPasses = 8;
  bool grew = true;
  for (int pass = 0; pass < kForwardPasses && grew && count < C; ++pass) {
    grew = false;
    for (std::uint32_t c = 0; c < C; ++c) {
      if (in[c]) continue;
      bool found = false;
      for (std::uint64_t r = sys.class_start[c]; r < sys.class_start[c + 1]; ++r)
        for (std::uint64_t j = sys.entry_start[r]; j < sys.entry_start[r + 1]; ++j)
          if (in[sys.entry_class[j]]) {
            if (!found || better(r, pi[c])) pi[c] = r, found = true;
            break;
          }
      if (found) in[c] = 1, ++count, grew = true;
    }
  }
  if (count == C) return true;
  if (!grew) return false;  // a pass that attracts nothing: the rest is never attracted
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
  std::deque<std::uint32_t> queue;
  for (std::uint32_t c = 0; c < C; ++c)
    if (in[c]) queue.push_back(c);
  while (!queue.empty()) {
    const std::uint32_t d = queue.front();
    queue.pop_front();
    for (std::uint64_t k = pred_start[d]; k < pred_start[d + 1]; ++k) {
      const std::uint64_t r = pred_row[k];
      const std::uint32_t c = row_class[r];
      if (!in[c]) pi[c] = r, in[c] = 1, ++count, queue.push_back(c);
    }
  }
  return count == C;
}

// Eigen parallelises each sparse product over omp_get_max_threads() threads: one region per
// BiCGSTAB product (a few ms each) loses to one thread (measured 3x on the shared 2-core
// machine), so the solves run on one. nthreads-var is per thread: other solves are unaffected.
struct SerialEigen {
  const int saved = omp_get_max_threads();
  SerialEigen() { omp_set_num_threads(1); }
  ~SerialEigen() { omp_set_num_threads(saved); }
  SerialEigen(const SerialEigen&) = delete;
  SerialEigen& operator=(const SerialEigen&) = delete;
};

// The linear solves of one policy's system M = I - P_pi: BiCGSTAB, or (direct) one UMFPACK LU
// of M, factorised at the first solve after the policy changed and reused for every right-hand
// side after (the certificate's w, refinement, the rounding floor). A Krylov solve of a policy's
// values that breaks down or stalls (not finite, or not converged with a relative residual above
// 1e-8: a near miss of a 1e-14 target stays usable, as the certificate checks it anyway) asks for
// the direct run; one whose answer is `checked` afterwards (w, refinement, the floor's f: each
// is kept only where a sweep or an exact inequality accepts it) needs only be finite.
class Solves {
public:
  Solves(bool direct, std::uint64_t memory, Eigen::Index max_iterations) : direct_(direct), memory_(memory) {
    krylov_.setMaxIterations(max_iterations);
  }
  bool direct() const { return direct_; }
  void policy_changed(const Matrix& M) {
    if (direct_) lu_.reset();
    else krylov_.compute(M);
  }
  // x <- M^-1 b (Krylov: to `tolerance`, from `guess`). False: no usable solution.
  bool solve(const Matrix& M, const Eigen::VectorXd& b, const Eigen::VectorXd& guess, double tolerance,
             Eigen::VectorXd& x, bool checked = false) {
    if (!direct_) {
      krylov_.setTolerance(tolerance);
      const SerialEigen serial;
      x = krylov_.solveWithGuess(b, guess);
      return x.allFinite() && (checked || krylov_.info() == Eigen::Success || krylov_.error() <= 1e-8);
    }
    if (!lu_) lu_ = factorise(M);
    x.resize(b.size());
    return lu_->solve(x.data(), b.data()) && x.allFinite();
  }

private:
  // M's rows sorted and duplicate-free (two entries into one collapsed class), as UMFPACK needs.
  std::unique_ptr<SparseLu> factorise(const Matrix& M) const {
    CyclicSystem cs;
    cs.n = static_cast<std::uint64_t>(M.rows());
    cs.start.assign(cs.n + 1, 0);
    cs.index.reserve(static_cast<std::size_t>(M.nonZeros())), cs.val.reserve(static_cast<std::size_t>(M.nonZeros()));
    std::vector<std::pair<SuiteSparse_long, double>> row;
    for (Eigen::Index r = 0; r < M.rows(); ++r) {
      row.clear();
      for (std::int64_t k = M.outerIndexPtr()[r]; k < M.outerIndexPtr()[r + 1]; ++k)
        row.emplace_back(SuiteSparse_long(M.innerIndexPtr()[k]), M.valuePtr()[k]);
      std::sort(row.begin(), row.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
      for (std::size_t k = 0; k < row.size(); ++k) {
        if (k > 0 && row[k].first == row[k - 1].first) cs.val.back() += row[k].second;
        else cs.index.push_back(row[k].first), cs.val.push_back(row[k].second);
      }
      cs.start[r + 1] = SuiteSparse_long(cs.index.size());
    }
    return std::make_unique<SparseLu>(cs, memory_, "policy iteration's sparse LU (UMFPACK)");
  }

  bool direct_;
  std::uint64_t memory_;
  Eigen::BiCGSTAB<Matrix> krylov_;
  std::unique_ptr<SparseLu> lu_;
};


// The certificate's candidate bounds lo = max(floor, x - d w), hi = x + d w (w at least 1); the
// relative 1e-12 covers the rounding of the sweep that checks them (values >= 0).
void certificate_bounds(std::span<const double> x, std::span<const double> w, double d, double floor,
                        std::vector<double>& lo, std::vector<double>& hi) {
  lo.resize(x.size()), hi.resize(x.size());
  for (std::size_t c = 0; c < x.size(); ++c) {
    const double wc = std::max(w[c], 1.0);
    lo[c] = std::max(floor, (x[c] - d * wc) * (1.0 - 1e-12));
    hi[c] = (x[c] + d * wc) * (1.0 + 1e-12) + 1e-300;
  }
}


enum class Run { certified, retry_direct, failed };

// One run of policy iteration from the proper policy `pi`, its solves Krylov or direct;
// `improvements` counts the policy steps of both runs (one cap for both). retry_direct (a Krylov
// solve that was not usable, or a certificate that failed) comes before anything is written to `it`.
Run run(const System& sys, bool maximise, double floor, const Limits& limits, std::vector<std::uint64_t> pi,
        bool direct, std::uint64_t& improvements, Iteration& it) {
  const std::uint32_t C = sys.classes();
  const Run unusable = direct ? Run::failed : Run::retry_direct;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(C), b(C), ones = Eigen::VectorXd::Ones(C);
  Solves solver(direct, limits.memory_bytes(),
                std::max<Eigen::Index>(1000, 20 * static_cast<Eigen::Index>(std::sqrt(double(C)))));
  // The matrix's storage, reserved once for any policy (a class's longest candidate), so no
  // step reallocates it (and faults it in again).
  Matrix M(C, C);
  std::uint64_t most = C;
  for (std::uint32_t c = 0; c < C; ++c) {
    std::uint64_t longest = 0;
    for (std::uint64_t r = sys.class_start[c]; r < sys.class_start[c + 1]; ++r)
      longest = std::max(longest, sys.entry_start[r + 1] - sys.entry_start[r]);
    most += longest;
  }
  M.reserve(static_cast<Eigen::Index>(most));
  prepare_big_block(M.valuePtr(), most * sizeof(double), limits.threads);
  prepare_big_block(M.innerIndexPtr(), most * sizeof(std::int64_t), limits.threads);
  std::vector<double> xv;
  const int threads = limits.threads ? static_cast<int>(limits.threads) : std::max(1, omp_get_max_threads());
  const std::uint64_t cap = std::min<std::uint64_t>(limits.max_iterations.value_or(1000), 1000);
  // A direct solve that has lost every digit: a value of the wrong sign (I - P_pi is an
  // M-matrix, its inverse and the constants are >= 0), or for a maximiser values beyond 2^48
  // times the largest constant (its values only rise, so the optimum's expected steps to leave
  // are beyond 2^48 too, or the solve's error is as large as its answer): beyond doubles.
  double top = 0.0;  // the largest constant of any candidate
  for (double k : sys.constant_lo) top = std::max(top, k);
  auto lost = [&](const Eigen::VectorXd& v) {
    const double most = v.cwiseAbs().maxCoeff();
    return v.minCoeff() < -1e-3 * most || (maximise && top > 0.0 && most > std::ldexp(top, 48));
  };
  // Policies seen by the direct run (hashes): with errors that large its improvement cycles
  // (2.5, 1.6e12, 2.2e12, 4.9e16, 2.5, ...); on a revisit it stops, to certify what it has.
  std::vector<std::uint64_t> seen;
  bool cycling = false;
  // Direct solves are tight from the start: there is no cheaper inexact one.
  for (bool changed = true, tight = direct; changed || !tight;) {
    if (limits.stop && limits.stop->load()) return Run::failed;
    // Inexact while the policy changes (1e-2, tenfold tighter each step, down to 1e-9: the
    // first policies are far from optimal, their values need few digits, and the later ones
    // are solved closely enough that noise cannot flip rows back and forth; fewer BiCGSTAB
    // iterations on the 10^7-entry model); once it is stable, solved once more, tightly.
    // Tight stays tight: its finer margin (below) needs values solved that closely.
    if (!changed) tight = true;
    const double tolerance = solve_tolerance(improvements, tight);
    if (improvements++ >= cap) return Run::failed;
    for (std::uint32_t c = 0; c < C; ++c) b[c] = sys.class_start[c] == sys.class_start[c + 1] ? 0.0 : sys.constant_lo[pi[c]];
    if (changed) leaving_matrix(sys, pi, M), solver.policy_changed(M);
    // Krylov: a breakdown, or not proper after all. Direct: every policy here is proper in exact
    // arithmetic (end components collapsed or removed; PI keeps it proper), so a singular or
    // non-finite factorisation, as a lost answer, says I - P_pi is singular in doubles.
    const bool solved = solver.solve(M, b, x, tolerance, x);
    if (direct && (!solved || lost(x))) return it.undetermined = true, Run::failed;
    if (!solved) return unusable;
    if (cycling) break;
    xv.assign(x.data(), x.data() + C);
    changed = false;
    // Each class improves on its own (a Jacobi step over x): the classes split across threads.
    // A row replaces the current one only where it gains more than the margin: 1e-12 of the
    // value while the solves are loose (their noise must not flip rows); after the tight solve
    // 1e-15, just above a row value's rounding (4 u of its terms) and at most the certificate's
    // d (>= 1e-15 max |x|), so a gain left unseen cannot break G(hi) <= hi: at values of 1e12
    // (1e-12 exits) actions differ by a reward of 1, which a 1e-12 margin (1.0) would hide.
#pragma omp parallel for if (threads > 1 && sys.entry_class.size() >= (1u << 18)) num_threads(threads) \
    schedule(static) reduction(|| : changed)
    for (std::uint32_t c = 0; c < C; ++c) {
      if (sys.class_start[c] == sys.class_start[c + 1]) continue;
      const double keep = row_value(sys, pi[c], xv), margin = margin_of(keep, tight);
      double best = keep;  // the current row stays unless another beats it by the margin
      for (std::uint64_t r = sys.class_start[c]; r < sys.class_start[c + 1]; ++r) {
        const double q = row_value(sys, r, xv);
        if (maximise ? q > std::max(best, keep + margin) : q < std::min(best, keep - margin)) pi[c] = r, best = q, changed = true;
      }
    }
    if (direct && changed) {
      std::uint64_t h = 1469598103934665603ull;  // FNV-1a over the choices
      for (std::uint64_t r : pi) h = (h ^ r) * 1099511628211ull;
      cycling = std::find(seen.begin(), seen.end(), h) != seen.end();
      seen.push_back(h);
    }
  }
  // Certificate: w ~ expected steps to leave under pi, d from the residual of x.
  double least = HUGE_VAL, d = 0.0;  // least: the smallest constant of a chosen row
  auto find_least = [&] {
    least = HUGE_VAL;
    for (std::uint32_t c = 0; c < C; ++c)
      if (sys.class_start[c] != sys.class_start[c + 1]) least = std::min(least, sys.constant_lo[pi[c]]);
  };
  find_least();
  Eigen::VectorXd need(C), size(C);  // per class: its residual and the rounding of its own row
  auto measure = [&] {  // xv = x, and d from its residual
    xv.assign(x.data(), x.data() + C);
    double residual = 0.0;
    for (std::uint32_t c = 0; c < C; ++c) {
      need[c] = 1e-300, size[c] = 0.0;
      if (sys.class_start[c] == sys.class_start[c + 1]) continue;
      const double r = std::abs(row_value(sys, pi[c], xv) - xv[c]);
      size[c] = std::abs(xv[c]) + std::abs(sys.constant_lo[pi[c]]);
      for (std::uint64_t j = sys.entry_start[pi[c]]; j < sys.entry_start[pi[c] + 1]; ++j)
        size[c] += sys.entry_p[j] * std::abs(xv[sys.entry_class[j]]);
      residual = std::max(residual, r), need[c] += 2.0 * r + 1e-15 * size[c];
    }
    d = certificate_d(residual, x.cwiseAbs().maxCoeff());
  };
  measure();
  // lo = x - d w, hi = x + d w, kept only if one sweep G maps them inside themselves.
  auto bounds = [&](const Eigen::VectorXd& w, std::vector<double>& lo, std::vector<double>& hi) {
    certificate_bounds(xv, {w.data(), static_cast<std::size_t>(w.size())}, d, floor, lo, hi);
  };
  auto certify = [&](const Eigen::VectorXd& w) {
    return certify_enclosure(sys, maximise, floor, xv, {w.data(), static_cast<std::size_t>(w.size())}, d, it);
  };
  // Where every chosen row costs at least `least` > 0, x / least bounds the expected steps
  // (x = c + P x >= least + P x) at no solve; used when the enclosure it gives is narrow
  // enough. Otherwise (probabilities, zero rewards), or when its check fails, w solves
  // (I - P) w = 1 loosely: w need not be exact, the sweep checks the bounds it gives.
  auto width = [&] { return rule_excess(limits, it.lo, it.hi, C); };  // > 0: the rule is not met
  bool certified = false;
  Eigen::VectorXd w;
  bool narrow = least > 0.0;  // the enclosure x / least gives meets a quarter of the rule
  const double half = narrow ? d * std::max(1.0, x.maxCoeff() / least) : 0.0;
  for (std::uint32_t c = 0; c < C && narrow; ++c) {
    narrow = 2.0 * half <= 0.25 * allowed_width(limits.tolerance_kind, limits.tolerance, xv[c] - half, xv[c] + half);
  }
  if (narrow) certified = certify(w = x / least);
  bool solved = !certified && solver.solve(M, ones, ones, 1e-6, w, true);
  if (!certified) certified = solved && certify(w);
  // The bound that every row must respect (hi for a maximiser, lo for a minimiser) is pi's value
  // for the constants moved by d per step (x +- d w). A row that ties with pi's at x (within the
  // margin, so also a gain the margin hid) but stays longer (larger w) beats pi there by d per
  // extra step, and the check fails: a 1e-12 loop's stay against its exit to 0 at values 0.5
  // (by 7e-16), a gain of 1e-24 at values 1e-12. Among the rows that tie, pi takes the one best
  // at that bound (the longest stay for a maximiser's hi), solved again, until it certifies; rows
  // worse at x are not taken (their longer stays would buy width, not value). Ties can close
  // into a loop whose only exits are 1e-24 leaks (a near end component, its value far below):
  // a step whose values leave the old [lo, hi] (or whose solve fails) is undone, and the check
  // has failed as before.
  constexpr int kBoundSteps = 8;
  for (int step = 0; !certified && solved && step < kBoundSteps; ++step) {
    std::vector<double> lo, hi;
    bounds(w, lo, hi);
    const std::vector<std::uint64_t> pi_before = pi;
    const Eigen::VectorXd x_before = x, w_before = w;
    const std::vector<double>& at = maximise ? hi : lo;
    bool moved = false;
    for (std::uint32_t c = 0; c < C; ++c) {
      if (sys.class_start[c] == sys.class_start[c + 1]) continue;
      const double keep = row_value(sys, pi[c], xv), margin = margin_of(keep, true);
      double best = row_value(sys, pi[c], at);
      for (std::uint64_t r = sys.class_start[c]; r < sys.class_start[c + 1]; ++r) {
        const double qx = row_value(sys, r, xv), q = row_value(sys, r, at);
        const bool ties = maximise ? qx >= keep - margin : qx <= keep + margin;
        if (ties && (maximise ? q > best : q < best)) pi[c] = r, best = q, moved = true;
      }
    }
    if (!moved || improvements++ >= cap) break;
    for (std::uint32_t c = 0; c < C; ++c) b[c] = sys.class_start[c] == sys.class_start[c + 1] ? 0.0 : sys.constant_lo[pi[c]];
    leaving_matrix(sys, pi, M), solver.policy_changed(M);
    bool kept = solver.solve(M, b, x, 1e-14, x) && !lost(x);
    for (std::uint32_t c = 0; c < C && kept; ++c) kept = maximise ? x[c] >= lo[c] : x[c] <= hi[c];
    if (!kept) {  // back to the policy before (M, the solver: only certified runs use them again)
      pi = pi_before, x = x_before, w = w_before;
      measure(), find_least();
      break;
    }
    measure(), find_least();
    solved = solver.solve(M, ones, ones, 1e-6, w, true);
    certified = solved && certify(w);
  }
  // Expected steps to leave beyond 2^48 (w estimates them, x / least bounds them where the
  // rewards do: a w solved on such a system is itself noise): one rounding per row, amplified
  // over them, reaches 1/16 of the values, and the double-precision sweep proves nothing (two
  // 1e-12 exits in a row, 1e24 steps, "certified" 2.4e74 for 2e24): undetermined in doubles.
  const double u = std::ldexp(1.0, -52);
  const double steps = std::max(w.maxCoeff(), least > 0.0 ? x.maxCoeff() / least : 0.0);
  if (!certified) {
    // The direct solve's answer fails its check. Where it has lost every digit (`lost`, or a
    // step count below 1: w >= 1 in exact arithmetic), or its steps are beyond 2^48, the LU's
    // forward error (about u times the condition of I - P_pi, at most 2 max w) reached the
    // solution itself: the system is beyond doubles, undetermined as below; else iterate.
    if (direct && solved && (w.minCoeff() < 0.5 || lost(x) || u * steps > 1.0 / 16))
      return it.undetermined = true, Run::failed;
    return unusable;  // not certified: the direct run, or iterate instead
  }
  if (u * steps > 1.0 / 16) return it.undetermined = true, Run::failed;
  // Sound but wider than the tolerance (large values, where x from a double solve keeps a
  // residual above rounding): iterative refinement, the residual c + P x - x summed in long
  // double, its correction solved by BiCGSTAB, the bounds checked again (a failed check keeps
  // the last certified ones). At most three rounds; interval iteration finishes the rest.
  // Still too wide where a slow exit (a 1e-12 loop: w ~ 1e12) meets the uniform d of the
  // largest values: the right-hand side weighted by each class's own need (d_c / d), so
  // classes whose residual and values are tiny get a tiny margin; kept if narrower.
  if (width() > 0.0) {
    const std::vector<double> lo = it.lo, hi = it.hi;
    const std::vector<std::uint64_t> best = it.best;
    const double before = width();
    Eigen::VectorXd u = need / d, wu;
    if (solver.solve(M, u, u, 1e-6, wu, true) && certify(wu) && width() < before) w = wu;
    else it.lo = lo, it.hi = hi, it.best = best;
  }
  for (int round = 0; round < 3 && width() > 0.0; ++round) {
    Eigen::VectorXd r(C);
    for (std::uint32_t c = 0; c < C; ++c) {
      if (sys.class_start[c] == sys.class_start[c + 1]) { r[c] = 0.0; continue; }
      long double q = sys.constant_lo[pi[c]];
      for (std::uint64_t j = sys.entry_start[pi[c]]; j < sys.entry_start[pi[c] + 1]; ++j)
        q += static_cast<long double>(sys.entry_p[j]) * x[sys.entry_class[j]];
      r[c] = static_cast<double>(q - x[c]);
    }
    Eigen::VectorXd e;
    if (!solver.solve(M, r, Eigen::VectorXd::Zero(C), 1e-10, e, true)) break;
    x += e;
    measure();
    if (!certify(w)) break;
  }
  // Still not met: is some target below the rounding floor f = (I - P)^-1 u s (u = 2^-52, s the
  // magnitude of each class's row), the error one rounding per row accumulates along the
  // expected path to leaving? f' from a loose solve, scaled by alpha so that (I - P) alpha f' <= u s
  // (summed in long double, 1 % to spare): then alpha f' <= f, since (I - P)^-1 >= 0 (pi proper).
  // That needs no sign of f': its entries below 0 (a loose solve's -3e-14 beside 2e8) are set to
  // 0, where they would have made the floor unknown and the solve sweep to its cap.
  if (width() > 0.0) {
    Eigen::VectorXd b = u * size, f;
    double alpha = solver.solve(M, b, b, 1e-6, f, true) ? HUGE_VAL : 0.0;
    if (alpha > 0.0) f = f.cwiseMax(0.0);
    for (std::uint32_t c = 0; c < C && alpha > 0.0; ++c) {
      if (sys.class_start[c] == sys.class_start[c + 1]) continue;
      long double q = f[c];
      for (std::uint64_t j = sys.entry_start[pi[c]]; j < sys.entry_start[pi[c] + 1]; ++j)
        q -= static_cast<long double>(sys.entry_p[j]) * f[sys.entry_class[j]];
      if (q > 0.0L) alpha = std::min(alpha, static_cast<double>(b[c] / q));
    }
    alpha = std::isfinite(alpha) ? 0.99 * alpha : 0.0;
    for (std::uint32_t c = 0; c < C && !it.below_floor; ++c)
      it.below_floor = allowed_width(limits.tolerance_kind, limits.tolerance, it.lo[c], it.hi[c]) < alpha * f[c];
  }
  it.sweeps += improvements + 1;
  return Run::certified;
}

}  // namespace

bool certify_enclosure(const System& sys, bool maximise, double floor, std::span<const double> x,
                       std::span<const double> w, double d, Iteration& it, const SweepHalo* halo) {
  const std::uint32_t C = sys.classes();
  bool finite = true;
  for (double v : w) finite = finite && std::isfinite(v);
  if (halo ? halo->max(finite ? 0.0 : 1.0) > 0.0 : !finite) return false;
  std::vector<double> lo, hi;
  certificate_bounds(x, w, d, floor, lo, hi);
  std::vector<double> glo = lo, ghi = hi;
  std::vector<std::uint64_t> best(C, 0);
  sweep(sys, sys.constant_lo, maximise, glo, &best, halo);
  sweep(sys, sys.constant_hi, maximise, ghi, nullptr, halo);
  bool holds = true;
  for (std::uint32_t c = 0; c < C && holds; ++c) holds = glo[c] >= lo[c] && ghi[c] <= hi[c];
  if (halo ? halo->max(holds ? 0.0 : 1.0) > 0.0 : !holds) return false;
  it.lo = std::move(glo), it.hi = std::move(ghi), it.best = std::move(best);
  return true;
}

double row_value(const System& sys, std::uint64_t r, const std::vector<double>& x) {
  double q = sys.constant_lo[r];
  for (std::uint64_t j = sys.entry_start[r]; j < sys.entry_start[r + 1]; ++j) q += sys.entry_p[j] * x[sys.entry_class[j]];
  return q;
}
// A row within the margin of the current one ties (run(): the improvement, the bound steps).
double margin_of(double keep, bool tight) { return (tight ? 1e-15 : 1e-12) * (1.0 + std::abs(keep)); }
double solve_tolerance(std::uint64_t improvements, bool tight) {
  return tight ? 1e-14 : std::max(1e-9, 1e-2 * std::pow(0.1, static_cast<double>(improvements)));
}

bool policy_iteration(const System& sys, bool maximise, double floor, const Limits& limits, Iteration& it) {
  const std::uint32_t C = sys.classes();
  if (C == 0 || sys.constant_lo != sys.constant_hi) return false;  // LRA's stay rows: interval iteration
  std::vector<std::uint64_t> pi(C, 0);
  for (std::uint32_t c = 0; c < C; ++c) pi[c] = sys.class_start[c];
  if (!attractor_policy(sys, maximise, pi)) return false;
  std::uint64_t improvements = 0;
  Run r = run(sys, maximise, floor, limits, pi, false, improvements, it);
  // Certified, but wider than the rule with no rounding floor in the way: what limits it is the
  // residual of BiCGSTAB's answer (on condition 1e12: a 0.019 enclosure of 0.0097, where the
  // floor is 3.7e-10), not doubles. The direct run's residual is rounding: kept if narrower.
  if (r == Run::certified && !it.below_floor && rule_excess(limits, it.lo, it.hi, C) > 0.0) {
    const double krylov_excess = rule_excess(limits, it.lo, it.hi, C);
    Iteration krylov = it;
    Run direct = Run::failed;
    try {
      direct = run(sys, maximise, floor, limits, pi, true, improvements, it);
    } catch (const ResourceError&) {  // past the memory limit or a minute of work
    }
    if (direct != Run::certified || !(it.below_floor || rule_excess(limits, it.lo, it.hi, C) < krylov_excess))
      it = std::move(krylov);
    return true;
  }
  if (r != Run::retry_direct) return r == Run::certified;
  // Direct where UMFPACK can: a factorisation over the memory limit or about a minute of work
  // (SparseLu's ResourceError, thrown at the first solve, before any certificate) leaves the
  // caller's interval iteration, as before.
  try {
    r = run(sys, maximise, floor, limits, std::move(pi), true, improvements, it);
  } catch (const ResourceError&) {
    return false;
  }
  return r == Run::certified;
}

}  // namespace apsolve::property_detail
