// The quotient system and its certified iteration: interval iteration (Baier, Klein, Leuschner,
// Parker, Wunderlich, CAV 2017) where an a-priori upper bound exists (probabilities, long-run
// averages), a sound upper bound from k-step reward and stay probability (Quatmann & Katoen,
// CAV 2018) where it does not (expected rewards). Both need the least fixed point to be the only one, which the callers
// arrange (probability-0 sets removed, end components collapsed into classes).
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <omp.h>

#include "apsolve/big_memory.hpp"
#include "detail.hpp"

namespace apsolve::property_detail {

System make_system(const Product& p, const std::vector<std::uint32_t>& cls, std::uint32_t classes,
                   const std::vector<double>& fixed, const Mask& row_ok, bool with_reward, unsigned threads,
                   const std::vector<double>& stay_lo, const std::vector<double>& stay_hi) {
  const auto& gs = p.M.group_start();
  const auto& rs = p.M.row_start();
  const auto& col = p.M.column();
  const auto& val = p.M.value();
  System sys;
  sys.class_of = cls;
  sys.fixed = fixed;
  // Members of each class, in node order.
  std::vector<std::uint64_t> member_start(classes + 1, 0), members;
  for (std::uint64_t v = 0; v < p.nodes(); ++v)
    if (cls[v] < classes) ++member_start[cls[v] + 1];  // an input (>= classes) has no rows here
  for (std::uint32_t c = 0; c < classes; ++c) member_start[c + 1] += member_start[c];
  members.resize(member_start[classes]);
  std::vector<std::uint64_t> fill(member_start.begin(), member_start.end() - 1);
  for (std::uint64_t v = 0; v < p.nodes(); ++v)
    if (cls[v] < classes) members[fill[cls[v]]++] = v;

  // A candidate: an allowed row that does not stay in its class (such a row is a cycle the
  // quotient drops).
  auto candidate = [&](std::uint32_t c, std::uint64_t r) {
    if (!row_ok.empty() && !row_ok[r]) return false;
    for (std::uint64_t j = rs[r]; j < rs[r + 1]; ++j)
      if (cls[col[j]] != c) return true;
    return false;
  };
  const bool stays = !stay_lo.empty();
  // Two passes over the classes, split across threads: count each class's candidates and
  // their entries into unknowns, then write them at the offsets the counts give (no growing
  // arrays, which at 10^7 entries move and fault in up to twice the system).
  const int nt = threads ? static_cast<int>(threads) : std::max(1, omp_get_max_threads());
  const bool parallel = nt > 1 && p.M.nnz() >= (1u << 18);
  std::vector<std::uint64_t> class_entries(classes + 1, 0);
  sys.class_start.assign(classes + 1, 0);
#pragma omp parallel for if (parallel) num_threads(nt) schedule(static)
  for (std::uint32_t c = 0; c < classes; ++c) {
    std::uint64_t rows = stays && !std::isnan(stay_lo[c]) ? 1 : 0, entries = 0;
    for (std::uint64_t m = member_start[c]; m < member_start[c + 1]; ++m)
      for (std::uint64_t r = gs[members[m]]; r < gs[members[m] + 1]; ++r) {
        if (!candidate(c, r)) continue;
        ++rows;
        for (std::uint64_t j = rs[r]; j < rs[r + 1]; ++j) entries += cls[col[j]] != kNone;
      }
    sys.class_start[c + 1] = rows, class_entries[c + 1] = entries;
  }
  for (std::uint32_t c = 0; c < classes; ++c)
    sys.class_start[c + 1] += sys.class_start[c], class_entries[c + 1] += class_entries[c];
  const std::uint64_t R = sys.class_start[classes];
  const std::uint64_t E = class_entries[classes];
  resize_big(sys.entry_class, E, threads), resize_big(sys.entry_p, E, threads);
  sys.entry_start.clear(), resize_big(sys.entry_start, R + 1, threads);
  resize_big(sys.constant_lo, R, threads), resize_big(sys.constant_hi, R, threads);
  resize_big(sys.source_row, R, threads), resize_big(sys.leaves, R, threads);
  sys.entry_start[0] = 0;
#pragma omp parallel for if (parallel) num_threads(nt) schedule(static)
  for (std::uint32_t c = 0; c < classes; ++c) {
    std::uint64_t q = sys.class_start[c], e = class_entries[c];
    for (std::uint64_t m = member_start[c]; m < member_start[c + 1]; ++m)
      for (std::uint64_t r = gs[members[m]]; r < gs[members[m] + 1]; ++r) {
        if (!candidate(c, r)) continue;
        double k = with_reward ? p.reward[r] : 0.0;
        bool leaves = false;
        for (std::uint64_t j = rs[r]; j < rs[r + 1]; ++j) {
          const std::uint32_t d = cls[col[j]];
          if (d == kNone) k += val[j] * fixed[col[j]], leaves = leaves || val[j] > 0.0;
          else sys.entry_class[e] = d, sys.entry_p[e++] = val[j];
        }
        sys.leaves[q] = leaves;
        sys.entry_start[q + 1] = e;
        sys.constant_lo[q] = sys.constant_hi[q] = k;
        sys.source_row[q++] = r;
      }
    if (stays && !std::isnan(stay_lo[c])) {
      sys.entry_start[q + 1] = e;
      sys.constant_lo[q] = stay_lo[c];
      sys.constant_hi[q] = stay_hi[c];
      sys.leaves[q] = 1;
      sys.source_row[q++] = kNoRow;
    }
  }
  return sys;
}

double sweep(const System& sys, const std::vector<double>& constant, bool maximise,
             std::vector<double>& x, std::vector<std::uint64_t>* best, const SweepHalo* halo) {
  double change = 0.0;
  const std::uint32_t own = sys.classes() - sys.shared;
  std::vector<double> part(sys.shared);  // the shared classes' values from this rank's candidates
  std::size_t segment = 0;
  for (std::uint32_t c = 0; c < sys.classes(); ++c) {
    while (halo && segment < halo->segments.size() && c == halo->segments[segment]) halo->refresh(segment++, x);
    double opt = maximise ? -HUGE_VAL : HUGE_VAL;
    std::uint64_t arg = sys.class_start[c];
    for (std::uint64_t r = sys.class_start[c]; r < sys.class_start[c + 1]; ++r) {
      double q = constant[r];
      for (std::uint64_t j = sys.entry_start[r]; j < sys.entry_start[r + 1]; ++j)
        q += sys.entry_p[j] * x[sys.entry_class[j]];
      if (maximise ? q > opt : q < opt) opt = q, arg = r;
    }
    if (best) (*best)[c] = arg;
    if (c >= own) {  // merged below; no candidate here: the merge's neutral (+-inf)
      part[c - own] = opt;
      continue;
    }
    if (sys.class_start[c] == sys.class_start[c + 1]) opt = 0.0;  // no candidate: nothing to gain
    change = std::max(change, std::abs(opt - x[c]));
    x[c] = opt;
  }
  while (halo && segment < halo->segments.size()) halo->refresh(segment++, x);  // every rank exchanges every phase
  if (halo) change = halo->max(std::max(change, halo->merge(sys, maximise, part, x)));
  return change;
}

namespace {

// A sound upper bound for expected rewards (the quotient's classes all leave it almost surely:
// every policy for max, the given proper policy `best` for min). After k Jacobi steps from 0,
// x_k bounds the reward of the first k steps and y_k the probability of still being inside;
// for every class V <= x_k + y_k sup V, so with ymax = max y_k < 1, sup V <= max x_k / (1 - ymax)
// and V <= x_k + y_k max x_k / (1 - ymax) (Quatmann & Katoen's sound value iteration, in its
// simplest form). The invariant V <= x + y sup V survives a step through any one row per class
// (for min: V* is at most any row's value), so for min each class follows `best`; with a halo a
// shared class follows the rank whose best candidate is optimal by the lower values `lo`, and
// for max takes the largest x and y over the ranks. None when the probability to remain does
// not fall below 1/2 within `budget` steps (best not proper).
std::optional<std::vector<double>> reward_upper_bound(const System& sys, bool maximise, const std::vector<std::uint64_t>& best,
                                       const std::vector<double>& lo, std::uint64_t budget, const SweepHalo* halo) {
  const std::uint32_t C = sys.classes(), own = C - sys.shared;
  auto value = [&](const std::vector<double>& x, std::uint64_t r, double constant) {
    for (std::uint64_t j = sys.entry_start[r]; j < sys.entry_start[r + 1]; ++j) constant += sys.entry_p[j] * x[sys.entry_class[j]];
    return constant;
  };
  auto has_rows = [&](std::uint32_t c) { return sys.class_start[c] < sys.class_start[c + 1]; };
  std::vector<char> follows(sys.shared, 1);  // min: this rank's best candidate is the shared class's
  if (halo && !maximise) {
    std::vector<double> score(sys.shared, HUGE_VAL);
    for (std::uint32_t m = 0; m < sys.shared; ++m)
      if (has_rows(own + m)) score[m] = value(lo, best[own + m], sys.constant_lo[best[own + m]]);
    follows = halo->holds_optimum(maximise, score);
  }
  std::vector<double> x(C + sys.inputs, 0.0), y(C + sys.inputs, 1.0), xn(C + sys.inputs), yn(C + sys.inputs);
  std::vector<double> px(sys.shared), py(sys.shared);
  for (std::uint64_t k = 0; k < budget; ++k) {
    for (std::size_t s = 0; halo && s < halo->segments.size(); ++s) halo->refresh(s, x), halo->refresh(s, y);
    double ymax = 0.0, xmax = 0.0;
    for (std::uint32_t c = 0; c < C; ++c) {
      double bx = 0.0, by = 0.0;
      bool first = true;
      auto row = [&](std::uint64_t r) {
        const double qx = value(x, r, sys.constant_hi[r]), qy = value(y, r, 0.0);
        bx = first ? qx : std::max(bx, qx), by = first ? qy : std::max(by, qy);
        first = false;
      };
      if (!has_rows(c)) {
        by = 0.0;
      } else if (maximise) {
        for (std::uint64_t r = sys.class_start[c]; r < sys.class_start[c + 1]; ++r) row(r);
      } else if (c < own || follows[c - own]) {
        row(best[c]);
      }
      if (c >= own) {  // merged below; the merge's neutral where this rank has no row to follow
        px[c - own] = first ? -HUGE_VAL : bx, py[c - own] = first ? -HUGE_VAL : by;
        continue;
      }
      xn[c] = bx, yn[c] = std::min(1.0, by);
    }
    if (halo) halo->merge(sys, true, px, xn), halo->merge(sys, true, py, yn);
    for (std::uint32_t c = 0; c < C; ++c) {
      yn[c] = std::min(1.0, yn[c]);
      ymax = std::max(ymax, yn[c]), xmax = std::max(xmax, xn[c]);
    }
    if (halo) ymax = halo->max(ymax), xmax = halo->max(xmax);
    x.swap(xn), y.swap(yn);
    if (ymax <= 0.5) {
      // Rounding: every product and sum above is within a relative 1e-12 of exact (rows are
      // short and non-negative); the margin covers it many times over.
      const double B = xmax / (1.0 - ymax) * (1.0 + 1e-9) + 1e-300;
      std::vector<double> hi(C + sys.inputs, 0.0);
      for (std::uint32_t c = 0; c < C; ++c) hi[c] = (x[c] + y[c] * B) * (1.0 + 1e-9) + 1e-300;
      return hi;
    }
  }
  return std::nullopt;
}

}  // namespace

double rule_excess(const Limits& limits, const std::vector<double>& lo, const std::vector<double>& hi,
                   std::uint32_t classes) {
  double most = -HUGE_VAL;
  for (std::uint32_t c = 0; c < classes; ++c)
    most = std::max(most, (hi[c] - lo[c]) - allowed_width(limits.tolerance_kind, limits.tolerance, lo[c], hi[c]));
  return most;
}

Iteration iterate(const System& sys, bool maximise, double lo0, double hi0, bool hi0_sound,
                  const Limits& limits, const SweepHalo* halo) {
  const std::uint32_t C = sys.classes();
  const double tol = limits.tolerance;
  const std::uint64_t cap = limits.max_iterations.value_or(10'000'000);
  Iteration it;
  it.lo.assign(C + sys.inputs, lo0);
  it.best.assign(C, 0);
  bool have_hi = hi0_sound;
  if (have_hi) it.hi.assign(C + sys.inputs, hi0);
  // Certified bounds from policy iteration's solution (distributed: the halo's, over the ranks).
  if (halo ? halo->policy_iteration(sys, maximise, lo0, limits, it) : policy_iteration(sys, maximise, lo0, limits, it)) {
    for (std::uint32_t c = 0; c < C && have_hi; ++c) it.hi[c] = std::min(it.hi[c], hi0);  // both sound
    have_hi = true;
    // A target below the rounding floor: no sweep in doubles gets there (it would spin to the cap).
    // (below_floor is agreed over the ranks; so is the excess, distributed.)
    if (it.below_floor) {
      const double e = rule_excess(limits, it.lo, it.hi, C);
      if ((halo ? halo->max(e) : e) > 0.0) return it.status = Status::precision_limit, it;
    }
  } else if (it.undetermined) {  // beyond double precision: the a-priori enclosure, honestly
    it.lo.assign(C + sys.inputs, lo0);  // what its certificate wrote is not a bound
    it.hi.assign(C + sys.inputs, have_hi ? hi0 : HUGE_VAL);
    return it.status = Status::precision_limit, it;
  }
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t bound_budget = 1000;  // steps of the upper bound's attempt, doubled on failure
  double settle_at = tol;  // rewards: bound from above once the lower iterates change by less
  auto width = [&] {
    double w = 0.0;
    for (std::uint32_t c = 0; c < C; ++c) w = std::max(w, it.hi[c] - it.lo[c]);
    return halo ? halo->max(w) : w;
  };
  // The stopping rule (absolute or relative, solvers.hpp), agreed over the ranks.
  auto met = [&] {
    const double e = rule_excess(limits, it.lo, it.hi, C);
    return (halo ? halo->max(e) : e) <= 0.0;
  };
  if (have_hi && met()) return it.status = Status::converged, it;
  while (it.sweeps < cap) {
    if (halo ? halo->stopped() : limits.stop && limits.stop->load()) return it.status = Status::interrupted, it;
    ++it.sweeps;
    const double dlo = sweep(sys, sys.constant_lo, maximise, it.lo, &it.best, halo);
    if (have_hi) {
      const double dhi = sweep(sys, sys.constant_hi, maximise, it.hi, nullptr, halo);
      // Both stay sound; rounding may cross them by an ulp where they meet.
      for (std::uint32_t c = 0; c < C; ++c) it.hi[c] = std::max(it.hi[c], it.lo[c]);
      const double w = width();  // distributed: reduced over the ranks, so every rank reports it
      report_sweep(limits, "interval iteration", it.sweeps, start, [w] { return w; });
      if (met()) return it.status = Status::converged, it;
      // Neither end moved (changes agreed over the ranks): every further sweep is this one.
      if (dlo == 0.0 && dhi == 0.0) return it.status = Status::precision_limit, it;
    } else {
      report_sweep(limits, "value iteration", it.sweeps, start, [] { return HUGE_VAL; });
      if (dlo <= settle_at) {
        // The lower iterates have settled: bound from above (for min along their greedy policy).
        std::optional<std::vector<double>> bound =
            reward_upper_bound(sys, maximise, it.best, it.lo, std::min(cap, bound_budget), halo);
        if (bound) {
          it.hi = std::move(*bound);
          have_hi = true;
          for (std::uint32_t c = 0; c < C; ++c) it.hi[c] = std::max(it.hi[c], it.lo[c]);
          if (met()) return it.status = Status::converged, it;
        } else {
          settle_at *= 0.5;  // not yet a proper policy (or a slow one): iterate closer first
          bound_budget *= 2;
        }
      }
    }
    if (!halo && C == 0) return it.status = Status::converged, it;  // distributed: the width decides
  }
  if (!have_hi) it.hi.assign(C, HUGE_VAL);
  return it;
}

}  // namespace apsolve::property_detail
