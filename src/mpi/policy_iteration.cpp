// Policy iteration over the ranks for P[F], P[U] and R[F] (docs/mpi.md, "Properties"): the
// serial run of src/properties/policy_iteration.cpp on each rank's part of the quotient system.
// A rank holds its own classes, every shared class (an end component spanning ranks) and the
// inputs (other ranks' nodes, filled by the SweepHalo's exchange). A policy is one candidate per
// own class and, per shared class, one candidate on one rank (its holder, agreed over the
// ranks). Its values solve (I - P_pi) x = c_pi over the own classes plus the shared ones (rank 0
// holds their entries) by the engine's KSP; each rank improves its own rows, the shared classes
// by one MAXLOC (MINLOC) reduction, and one reduction says whether anything changed. The answer
// is certified by the serial certify_enclosure, its checking sweep the distributed one (the
// halo's), so the bounds are the same proof as serially. No UMFPACK retry (its LU is serial):
// where the Krylov run does not certify, the interval iteration runs, as before.
#include "policy_iteration.hpp"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace apsolve::mpi {

using namespace property_detail;

namespace {

struct Located {
  double value;
  int rank;
};

class Part {
public:
  Part(const DistributedOperators& ops, const System& sys, const SweepHalo& halo, bool maximise)
      : ops_(ops), sys_(sys), halo_(halo), maximise_(maximise), C_(sys.classes()), shared_(sys.shared),
        own_(C_ - shared_), root_(ops.rank() == 0), pi_(C_, kNoRow), holder_(shared_, -1),
        full_(C_ + sys.inputs, 0.0), part_(shared_) {}

  std::uint64_t local_size() const { return own_ + (root_ ? shared_ : 0); }
  std::uint64_t chosen(std::uint32_t c) const { return pi_[c]; }
  const std::vector<double>& full() const { return full_; }
  std::vector<double>& full() { return full_; }

  // `local` (this rank's entries) spread to every class and input of `out`.
  void spread(const double* local, std::vector<double>& out) const {
    std::copy(local, local + own_, out.begin());
    if (root_) std::copy(local + own_, local + own_ + shared_, out.begin() + own_);
    if (shared_) MPI_Bcast(out.data() + own_, static_cast<int>(shared_), MPI_DOUBLE, 0, ops_.comm());
    for (std::size_t s = 0; s < halo_.segments.size(); ++s) halo_.refresh(s, out);
  }

  // Per class (own, then shared on rank 0): f(chosen row) where one is chosen, `none` where the
  // class has no candidate anywhere (the sweep's 0: a row of the identity).
  template <class F>
  void per_class(double* out, double none, F&& f) const {
    for (std::uint32_t c = 0; c < own_; ++c) out[c] = pi_[c] == kNoRow ? none : f(c, pi_[c]);
    if (!shared_) return;
    for (std::uint32_t m = 0; m < shared_; ++m) {
      const std::uint32_t c = own_ + m;
      part_[m] = pi_[c] != kNoRow ? f(c, pi_[c]) : holder_[m] < 0 && root_ ? none : 0.0;
    }
    MPI_Allreduce(MPI_IN_PLACE, part_.data(), static_cast<int>(shared_), MPI_DOUBLE, MPI_SUM, ops_.comm());
    if (root_) std::copy(part_.begin(), part_.end(), out + own_);
  }

  double row(std::uint64_t r, const std::vector<double>& x) const { return row_value(sys_, r, x); }

  // y = (I - P_pi) x, collective.
  void apply(const double* x, double* y) {
    spread(x, full_);
    per_class(y, 0.0, [&](std::uint32_t c, std::uint64_t r) {
      double q = full_[c];
      for (std::uint64_t j = sys_.entry_start[r]; j < sys_.entry_start[r + 1]; ++j) q -= sys_.entry_p[j] * full_[sys_.entry_class[j]];
      return q;
    });
    if (root_)  // a shared class without candidates: its row is the identity's
      for (std::uint32_t m = 0; m < shared_; ++m) y[own_ + m] = holder_[m] < 0 ? full_[own_ + m] : y[own_ + m];
  }
  void diagonal(double* d) const {
    per_class(d, 1.0, [&](std::uint32_t c, std::uint64_t r) {
      double q = 1.0;
      for (std::uint64_t j = sys_.entry_start[r]; j < sys_.entry_start[r + 1]; ++j)
        if (sys_.entry_class[j] == c) q -= sys_.entry_p[j];
      return q > 0.0 ? q : 1.0;  // a scaling only: any positive one is exact
    });
  }
  void constants(double* b) const {
    per_class(b, 0.0, [&](std::uint32_t, std::uint64_t r) { return sys_.constant_lo[r]; });
  }

  // attractor_policy over the ranks: classes attracted in passes from the candidates that leave
  // the system (an entry to a fixed node), each pass one exchange of the flags and one
  // reduction; a shared class by its best qualifying candidate over the ranks. Every chosen row
  // enters a class attracted before it, so the policy is proper. False (agreed) where some
  // class is never attracted.
  bool attract() {
    std::vector<double> in(C_ + sys_.inputs, 0.0);
    auto has_rows = [&](std::uint32_t c) { return sys_.class_start[c] < sys_.class_start[c + 1]; };
    std::vector<double> anywhere(shared_);
    for (std::uint32_t m = 0; m < shared_; ++m) anywhere[m] = has_rows(own_ + m);
    if (shared_)
      MPI_Allreduce(MPI_IN_PLACE, anywhere.data(), static_cast<int>(shared_), MPI_DOUBLE, MPI_MAX, ops_.comm());
    for (std::uint32_t c = 0; c < C_; ++c)
      if (c < own_ ? !has_rows(c) : anywhere[c - own_] == 0.0) in[c] = 1.0;
    auto better = [&](std::uint64_t r, std::uint64_t than) {
      return maximise_ ? sys_.constant_lo[r] > sys_.constant_lo[than] : sys_.constant_lo[r] < sys_.constant_lo[than];
    };
    // A class's best qualifying candidate (kNoRow: none); the first pass takes leaving ones.
    auto pick = [&](std::uint32_t c, bool first) {
      std::uint64_t chosen = kNoRow;
      for (std::uint64_t r = sys_.class_start[c]; r < sys_.class_start[c + 1]; ++r) {
        bool qualifies = first && sys_.leaves[r];
        for (std::uint64_t j = sys_.entry_start[r]; j < sys_.entry_start[r + 1] && !first && !qualifies; ++j)
          qualifies = in[sys_.entry_class[j]] != 0.0;
        if (qualifies && (chosen == kNoRow || better(r, chosen))) chosen = r;
      }
      return chosen;
    };
    std::vector<std::uint64_t> arg(shared_);
    std::vector<Located> at(shared_);
    for (bool first = true, grew = true; first || grew; first = false) {
      if (!first) spread_flags(in);
      bool mine = false;
      for (std::uint32_t c = 0; c < own_; ++c)
        if (in[c] == 0.0 && (pi_[c] = pick(c, first)) != kNoRow) in[c] = 1.0, mine = true;
      for (std::uint32_t m = 0; m < shared_; ++m) {
        const std::uint32_t c = own_ + m;
        arg[m] = in[c] == 0.0 ? pick(c, first) : kNoRow;
        at[m] = {arg[m] == kNoRow ? neutral() : sys_.constant_lo[arg[m]], ops_.rank()};
      }
      if (shared_) agree(at);
      for (std::uint32_t m = 0; m < shared_; ++m) {
        if (in[own_ + m] != 0.0 || at[m].value == neutral()) continue;
        holder_[m] = at[m].rank, in[own_ + m] = 1.0, mine = true;
        pi_[own_ + m] = at[m].rank == ops_.rank() ? arg[m] : kNoRow;
      }
      grew = ops_.any(mine);
    }
    bool all = true;
    for (std::uint32_t c = 0; c < C_; ++c) all = all && in[c] != 0.0;
    return !ops_.any(!all);
  }

  // One improvement step on full(): each own class as the serial step (a row replaces the
  // current one only where it gains more than the margin), a shared class by the best candidate
  // over the ranks against its holder's. Returns whether any rank changed a row.
  bool improve(bool tight) {
    bool changed = false;
    for (std::uint32_t c = 0; c < own_; ++c) {
      if (pi_[c] == kNoRow) continue;
      const double keep = row(pi_[c], full_), margin = margin_of(keep, tight);
      double best = keep;
      for (std::uint64_t r = sys_.class_start[c]; r < sys_.class_start[c + 1]; ++r) {
        const double q = row(r, full_);
        if (maximise_ ? q > std::max(best, keep + margin) : q < std::min(best, keep - margin)) pi_[c] = r, best = q, changed = true;
      }
    }
    if (shared_) {
      std::vector<double> keep(shared_);
      std::vector<std::uint64_t> arg(shared_, kNoRow);
      std::vector<Located> at(shared_);
      for (std::uint32_t m = 0; m < shared_; ++m) {
        const std::uint32_t c = own_ + m;
        keep[m] = pi_[c] != kNoRow ? row(pi_[c], full_) : 0.0;
        double best = neutral();
        for (std::uint64_t r = sys_.class_start[c]; r < sys_.class_start[c + 1]; ++r)
          if (const double q = row(r, full_); maximise_ ? q > best : q < best) best = q, arg[m] = r;
        at[m] = {best, ops_.rank()};
      }
      MPI_Allreduce(MPI_IN_PLACE, keep.data(), static_cast<int>(shared_), MPI_DOUBLE, MPI_SUM, ops_.comm());
      agree(at);
      for (std::uint32_t m = 0; m < shared_; ++m) {
        if (holder_[m] < 0) continue;
        const double margin = margin_of(keep[m], tight);
        if (!(maximise_ ? at[m].value > keep[m] + margin : at[m].value < keep[m] - margin)) continue;
        holder_[m] = at[m].rank, changed = true;
        pi_[own_ + m] = at[m].rank == ops_.rank() ? arg[m] : kNoRow;
      }
    }
    return ops_.any(changed);
  }

  // Over the chosen rows: the smallest constant, the largest residual |c + P x - x| of full().
  double least() const {
    double l = HUGE_VAL;
    for (std::uint32_t c = 0; c < C_; ++c)
      if (pi_[c] != kNoRow) l = std::min(l, sys_.constant_lo[pi_[c]]);
    return -ops_.max(-l);
  }
  double residual() const {
    double r = 0.0;
    for (std::uint32_t c = 0; c < C_; ++c)
      if (pi_[c] != kNoRow) r = std::max(r, std::abs(row(pi_[c], full_) - full_[c]));
    return ops_.max(r);
  }

private:
  double neutral() const { return maximise_ ? -HUGE_VAL : HUGE_VAL; }
  void agree(std::vector<Located>& at) const {  // the lowest rank among equals
    MPI_Allreduce(MPI_IN_PLACE, at.data(), static_cast<int>(at.size()), MPI_DOUBLE_INT, maximise_ ? MPI_MAXLOC : MPI_MINLOC,
                  ops_.comm());
  }
  void spread_flags(std::vector<double>& in) const {
    for (std::size_t s = 0; s < halo_.segments.size(); ++s) halo_.refresh(s, in);
  }

  const DistributedOperators& ops_;
  const System& sys_;
  const SweepHalo& halo_;
  const bool maximise_;
  const std::uint32_t C_, shared_, own_;
  const bool root_;
  std::vector<std::uint64_t> pi_;  // per class: its chosen candidate here, kNoRow: none here
  std::vector<int> holder_;        // per shared class: the rank holding its candidate (-1: none anywhere)
  std::vector<double> full_;       // scratch: x over classes and inputs
  mutable std::vector<double> part_;
};

}  // namespace

bool distributed_policy_iteration(const DistributedOperators& ops, const System& sys, const SweepHalo& halo,
                                  bool maximise, double floor, const Limits& limits, Iteration& it) {
  const std::uint32_t own = sys.classes() - sys.shared;
  const std::uint64_t classes = ops.sum(own) + sys.shared;
  // LRA's stay rows ([lo, hi] constants): interval iteration, as serially.
  if (classes == 0 || ops.any(sys.constant_lo != sys.constant_hi)) return false;
  Part part(ops, sys, halo, maximise);
  if (!part.attract()) return false;
  const std::uint64_t n = part.local_size();
  std::vector<double> x(n, 0.0), b(n), diagonal(n);
  const std::uint64_t max_its = std::max<std::uint64_t>(1000, 20 * static_cast<std::uint64_t>(std::sqrt(double(classes))));
  const std::uint64_t cap = std::min<std::uint64_t>(limits.max_iterations.value_or(1000), 1000);
  const DistributedOperators::LinearMap apply = [&](const double* in, double* out) { part.apply(in, out); };
  auto local_max = [&](const std::vector<double>& v, bool absolute) {
    double m = -HUGE_VAL;
    for (double e : v) m = std::max(m, absolute ? std::abs(e) : e);
    return ops.max(m);
  };
  std::uint64_t improvements = 0;
  // The serial schedule: inexact solves while the policy changes (1e-2, tenfold tighter each
  // step, down to 1e-9), then one tight solve (1e-14) and its finer margin.
  for (bool changed = true, tight = false; changed || !tight;) {
    if (halo.stopped()) return false;  // the caller's iteration reports the interruption
    if (!changed) tight = true;
    const double tolerance = solve_tolerance(improvements, tight);
    if (improvements++ >= cap) return false;
    if (changed) part.constants(b.data()), part.diagonal(diagonal.data());
    if (local_max(b, true) == 0.0) {
      std::fill(x.begin(), x.end(), 0.0);  // no constants: the values are 0 (KSP's rtol has no scale)
    } else {
      const DistributedOperators::KrylovRun run = ops.krylov(apply, diagonal, b, x, tolerance, max_its);
      // A breakdown or a stall (not a near miss of a tight target): no certificate here.
      if (!run.finite || !(run.converged || run.relative_residual <= 1e-8)) return false;
    }
    part.spread(x.data(), part.full());
    changed = part.improve(tight);
  }
  // The serial certificate: d from the residual, w = x / least where every chosen row costs at
  // least `least` > 0 and the enclosure it gives is narrow enough, else (I - P) w = 1 loosely.
  const std::vector<double> xs = part.full();
  const double least = part.least(), xmax = local_max(x, false);
  const double d = certificate_d(part.residual(), local_max(x, true));
  bool narrow = least > 0.0;
  const double half = narrow ? d * std::max(1.0, xmax / least) : 0.0;
  for (std::uint32_t c = 0; c < sys.classes() && narrow; ++c)
    narrow = 2.0 * half <= 0.25 * allowed_width(limits.tolerance_kind, limits.tolerance, xs[c] - half, xs[c] + half);
  narrow = !ops.any(!narrow);
  // Expected steps to leave beyond 2^48: the double-precision sweep proves nothing (serially
  // "undetermined"); checked before a certificate is written, so the interval iteration then
  // starts as before.
  double steps = least > 0.0 ? xmax / least : 0.0;
  auto resolved = [&] { return std::ldexp(1.0, -52) * steps <= 1.0 / 16; };
  std::vector<double> w(xs.size());
  bool certified = false;
  if (narrow && resolved()) {
    for (std::size_t i = 0; i < xs.size(); ++i) w[i] = xs[i] / least;
    certified = certify_enclosure(sys, maximise, floor, xs, w, d, it, &halo);
  }
  if (!certified) {
    std::vector<double> ones(n, 1.0), wl(n, 1.0);
    if (!ops.krylov(apply, diagonal, ones, wl, 1e-6, max_its).finite) return false;
    steps = std::max(steps, local_max(wl, false));
    if (!resolved()) return false;
    part.spread(wl.data(), w);
    certified = certify_enclosure(sys, maximise, floor, xs, w, d, it, &halo);
  }
  if (!certified) return false;
  // Wider than the tolerance: the serial remedies, in its order. w from the right-hand side
  // weighted by each class's own need (kept if narrower); up to three rounds of iterative
  // refinement (the residual summed in long double, its correction by KSP); then whether some
  // target lies below the rounding floor alpha f' (f' solving (I - P) f' = u s loosely, scaled
  // so that (I - P) alpha f' <= u s), which makes the caller answer precision_limit.
  const double u = std::ldexp(1.0, -52);
  auto width = [&] { return halo.max(rule_excess(limits, it.lo, it.hi, sys.classes())); };
  std::vector<double> xl = x, need(n), size(n);
  auto measure = [&] {  // part.full() = x spread, d, and each class's need and size
    part.spread(xl.data(), part.full());
    const std::vector<double>& f = part.full();
    part.per_class(size.data(), 0.0, [&](std::uint32_t c, std::uint64_t r) {
      double z = std::abs(f[c]) + std::abs(sys.constant_lo[r]);
      for (std::uint64_t j = sys.entry_start[r]; j < sys.entry_start[r + 1]; ++j) z += sys.entry_p[j] * std::abs(f[sys.entry_class[j]]);
      return z;
    });
    std::vector<double> res(n);
    part.per_class(res.data(), 0.0, [&](std::uint32_t c, std::uint64_t r) { return std::abs(part.row(r, f) - f[c]); });
    for (std::uint64_t i = 0; i < n; ++i) need[i] = 1e-300 + 2.0 * res[i] + 1e-15 * size[i];
    return certificate_d(part.residual(), local_max(xl, true));
  };
  if (width() > 0.0) {
    const double dd = measure();
    const Iteration saved = it;
    const double before = width();
    std::vector<double> rhs(n), wl(n);
    for (std::uint64_t i = 0; i < n; ++i) rhs[i] = wl[i] = need[i] / dd;
    std::vector<double> wu(xs.size());
    bool kept = ops.krylov(apply, diagonal, rhs, wl, 1e-6, max_its).finite;
    if (kept) part.spread(wl.data(), wu), kept = certify_enclosure(sys, maximise, floor, xs, wu, d, it, &halo) && width() < before;
    if (kept) w = std::move(wu);
    else it = saved;
  }
  for (int round = 0; round < 3 && width() > 0.0; ++round) {
    part.spread(xl.data(), part.full());
    const std::vector<double>& f = part.full();
    std::vector<double> r(n), e(n, 0.0);
    part.per_class(r.data(), 0.0, [&](std::uint32_t c, std::uint64_t row) {
      long double q = sys.constant_lo[row];
      for (std::uint64_t j = sys.entry_start[row]; j < sys.entry_start[row + 1]; ++j)
        q += static_cast<long double>(sys.entry_p[j]) * f[sys.entry_class[j]];
      return static_cast<double>(q - f[c]);
    });
    if (!ops.krylov(apply, diagonal, r, e, 1e-10, max_its).finite) break;
    for (std::uint64_t i = 0; i < n; ++i) xl[i] += e[i];
    const double dr = measure();
    if (!certify_enclosure(sys, maximise, floor, part.full(), w, dr, it, &halo)) break;
  }
  if (width() > 0.0) {
    measure();
    std::vector<double> b(n), fl(n);
    for (std::uint64_t i = 0; i < n; ++i) b[i] = fl[i] = u * size[i];
    double alpha = ops.krylov(apply, diagonal, b, fl, 1e-6, max_its).finite ? HUGE_VAL : 0.0;
    for (double& v : fl) v = std::max(v, 0.0);
    std::vector<double> ff(xs.size());
    part.spread(fl.data(), ff);
    std::vector<double> q(n, 0.0);
    part.per_class(q.data(), 0.0, [&](std::uint32_t c, std::uint64_t r) {
      long double z = ff[c];
      for (std::uint64_t j = sys.entry_start[r]; j < sys.entry_start[r + 1]; ++j)
        z -= static_cast<long double>(sys.entry_p[j]) * ff[sys.entry_class[j]];
      return static_cast<double>(z);
    });
    for (std::uint64_t i = 0; i < n; ++i)
      if (q[i] > 0.0) alpha = std::min(alpha, b[i] / q[i]);
    alpha = -ops.max(-alpha);
    alpha = std::isfinite(alpha) ? 0.99 * alpha : 0.0;
    bool below = false;
    for (std::uint32_t c = 0; c < sys.classes() && !below; ++c)
      below = allowed_width(limits.tolerance_kind, limits.tolerance, it.lo[c], it.hi[c]) < alpha * ff[c];
    it.below_floor = ops.any(below);
  }
  it.sweeps += improvements + 1;
  return true;
}

}  // namespace apsolve::mpi
