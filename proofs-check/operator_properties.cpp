// Properties of the c-persistent operators (Sec. 3.1-3.2, App. A-C): Theorem 1, Corollary 1,
// Lemma 1, Theorem 2, Lemma 2 and the complexity Remark. The library is driven through its
// public operators; the reference side uses ref (tests/reference: digit arithmetic, dense solves).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "apsolve/backup.hpp"
#include "apsolve/operators.hpp"
#include "apsolve/solvers.hpp"
#include "properties.hpp"
#include "reference.hpp"

namespace proofs {

// Definition 1 by digits: the operators' table layout (X_t per phase) and successor phase are
// the schedule's. The checks below index the operators' tables with the reference layout, so
// a mismatch ends the property here (as a violation).
bool follows_schedule(const apsolve::PhaseOperators& ops, const ref::Digits& d, Tally& tally) {
  bool ok = ops.period() == d.L;
  std::string what = ok ? "" : fmt::format("period {} instead of {}", ops.period(), d.L);
  for (std::uint32_t t = 0; ok && t < d.L; ++t) {
    if (ops.fixed_count(t) != d.fixed_count(t))
      ok = false, what = fmt::format("phase {} has X_t = {} fixed parts, the schedule {}", t, ops.fixed_count(t), d.fixed_count(t));
    else if (ops.next_phase(t) != (t + 1) % d.L)
      ok = false, what = fmt::format("phase {} is followed by phase {}, not {}", t, ops.next_phase(t), (t + 1) % d.L);
  }
  tally.check(ok, ok ? -INFINITY : INFINITY, [&] { return "the operators do not follow the schedule: " + what; });
  // The modulus the solvers turn residuals into bounds with is gamma^L (Theorem 1, Lemma 2),
  // computed here by repeated multiplication; two-sided, to the rounding of pow.
  double gL = 1.0;
  for (std::uint32_t t = 0; t < d.L; ++t) gL *= ops.model().discount;
  const double used = ops.contraction_modulus(), gap = std::abs(used - gL), allowed = 1e-14 * gL + 1e-300;
  tally.check(gap <= allowed, gap / allowed, [&] {
    return fmt::format("the operators' contraction modulus is {:.17g}, gamma^L = {:.17g}", used, gL);
  });
  return ok;
}

using apsolve::Model;
using apsolve::PeriodicPolicy;
using apsolve::PhaseOperators;
using apsolve::ValueTables;

namespace {

constexpr int kPairKinds = 5;
const char* const kPairName[kPairKinds] = {"constant shift", "uniform", "random signs",
                                           "one entry", "nonnegative"};

double tables_max(const ValueTables& W) {
  double m = 0.0;
  for (const auto& t : W) m = std::max(m, max_abs(t));
  return m;
}

double worst_gap(std::span<const double> a, std::span<const double> b) {
  double m = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

std::vector<double> random_vector(std::size_t n, std::mt19937_64& rng, double lo, double hi) {
  std::vector<double> v(n);
  for (double& x : v) x = uniform(rng, lo, hi);
  return v;
}

// W2 - W1 for the contraction pairs. Constant shifts make the bound tight (ratio exactly
// gamma^L), the others probe it from below.
std::vector<double> difference(int kind, std::size_t n, double kappa, std::mt19937_64& rng) {
  std::vector<double> d(n, 0.0);
  switch (kind) {
    case 0: std::fill(d.begin(), d.end(), kappa); break;
    case 1: d = random_vector(n, rng, -kappa, kappa); break;
    case 2: for (double& x : d) x = apsolve::uniform_below(rng, 2) ? kappa : -kappa; break;
    case 3: d[apsolve::uniform_below(rng, n)] = kappa; break;
    default:
      d = random_vector(n, rng, 0.0, kappa);
      d[apsolve::uniform_below(rng, n)] = kappa;
  }
  return d;
}

// The size of W2 - W1. H is affine, so the ratio does not depend on it in exact arithmetic;
// making gamma^L ||W1 - W2|| dominate the tables and the rewards by 10^4 keeps rounding
// (about L * (row + 3) * 2^-53 relative) far below the 1e-12 the check allows.
double pair_scale(const Model& m, double table_scale) {
  const double gL = std::pow(m.discount, m.period());
  const double base = 1.0 + table_scale + max_abs(m.reward) / (1.0 - m.discount);
  return std::min(1e4 * base / std::max(gL, 1e-300), 1e15);
}

// Q-form of an L-step operator: W_t = sel(Q), the one-step backups t-1, ..., t+1, then
// Q' = T_t W_{t+1} (q_table). `sel` fills W[t] from Q, `phase` is one backup.
template <class Select, class Phase>
std::vector<double> on_q(const PhaseOperators& ops, std::uint32_t t, const std::vector<double>& Q,
                         Select&& sel, Phase&& phase) {
  const std::uint32_t L = ops.period();
  ValueTables W = ops.layout().zero_tables();
  sel(t, Q, W[t]);
  for (std::uint32_t j = 1; j < L; ++j) phase((t + L - j) % L, W);
  std::vector<double> out;
  ops.q_table(t, W, out);
  return out;
}

// Theorem 1 / Lemma 2 on one operator: random pairs differing only in W_t (value form, every
// phase; H_0 is evaluation_cycle / optimal_cycle) and random pairs of full Q tables.
struct Contraction {
  std::function<void(std::uint32_t, ValueTables&)> tables;  // W[t] <- H_t W[t]
  std::function<std::vector<double>(std::uint32_t, const std::vector<double>&)> q;
};

void check_contraction(const Model& m, const PhaseOperators& ops, const Contraction& H,
                       double claimed, const char* claim, std::mt19937_64& rng, Tally& tally) {
  const std::uint32_t L = m.period();
  const std::uint64_t SA = std::uint64_t{m.num_states()} * m.num_actions();
  auto record = [&](double ratio, std::uint32_t t, const char* form, int kind) {
    double margin = claimed > 0 ? ratio / claimed : (ratio == 0 ? 0.0 : INFINITY);
    // A constant shift W + c 1 moves H W by exactly gamma^L c (rows are stochastic), so there
    // the claim is two-sided: a modulus that is too large fails as well as one too small.
    if (kind == 0 && ratio < claimed * (1 - 1e-12)) margin = ratio > 0 ? claimed / ratio : INFINITY;
    tally.check(margin <= 1 + 1e-12, margin, [&] {
      return fmt::format("H_{} ({} form, {} pair): ||H W1 - H W2|| / ||W1 - W2|| = {:.17g}, claimed modulus {} = {:.17g}",
                         t, form, kPairName[kind], ratio, claim, claimed);
    });
  };
  for (int kind = 0; kind < kPairKinds; ++kind)
    for (std::uint32_t t = 0; t < L; ++t) {
      ValueTables W1 = ops.layout().zero_tables();
      for (auto table : W1) std::ranges::copy(random_vector(table.size(), rng, -5.0, 5.0), table.begin());
      const std::vector<double> D = difference(kind, W1[t].size(), pair_scale(m, 5.0), rng);
      ValueTables W2 = W1;  // the other tables are equal (and overwritten by the cycle)
      for (std::size_t i = 0; i < D.size(); ++i) W2[t][i] += D[i];
      H.tables(t, W1);
      H.tables(t, W2);
      record(worst_gap(W1[t], W2[t]) / max_abs(D), t, "value-table", kind);

      const std::vector<double> Q1 = random_vector(SA, rng, -5.0, 5.0);
      const std::vector<double> E = difference(kind, SA, pair_scale(m, 5.0), rng);
      std::vector<double> Q2 = Q1;
      for (std::size_t i = 0; i < E.size(); ++i) Q2[i] += E[i];
      record(worst_gap(H.q(t, Q1), H.q(t, Q2)) / max_abs(E), t, "Q-table", kind);
    }
}

void theorem1(const Model& m, std::mt19937_64& rng, const Context& ctx, Tally& tally) {
  const ref::Digits d(m);
  const auto owned = ctx.operators(m);
  const PhaseOperators& ops = *owned;
  if (!follows_schedule(ops, d, tally)) return;
  const std::uint32_t L = m.period(), A = m.num_actions();
  const double gL = std::pow(m.discount, L);
  // --inject-fault claims half the modulus: the constant-shift pairs then fail everywhere.
  const double claimed = ctx.inject_fault ? 0.5 * gL : gL;
  for (int p = 0; p < 3; ++p) {
    const PeriodicPolicy pi = ref::random_policy(m, d, rng);
    Contraction H;
    H.tables = [&](std::uint32_t t, ValueTables& W) {
      if (t == 0) ops.evaluation_cycle(pi, W);
      else
        for (std::uint32_t j = 1; j <= L; ++j) ops.evaluate_phase((t + L - j) % L, pi, W);
    };
    H.q = [&](std::uint32_t t, const std::vector<double>& Q) {
      auto sel = [&](std::uint32_t u, const std::vector<double>& Qu, std::span<double> Wu) {
        const std::uint32_t X = d.fixed_count(u);
        for (std::size_t i = 0; i < Wu.size(); ++i) Wu[i] = Qu[(i / X) * A + pi.actions[u][i]];
      };
      return on_q(ops, t, Q, sel, [&](std::uint32_t u, ValueTables& W) { ops.evaluate_phase(u, pi, W); });
    };
    check_contraction(m, ops, H, claimed, ctx.inject_fault ? "0.5 gamma^L (injected fault)" : "gamma^L",
                      rng, tally);
  }
}

void lemma2(const Model& m, std::mt19937_64& rng, const Context& ctx, Tally& tally) {
  const ref::Digits d(m);
  const auto owned = ctx.operators(m);
  const PhaseOperators& ops = *owned;
  if (!follows_schedule(ops, d, tally)) return;
  const std::uint32_t L = m.period(), A = m.num_actions();
  Contraction H;
  H.tables = [&](std::uint32_t t, ValueTables& W) {
    if (t == 0) ops.optimal_cycle(W);
    else
      for (std::uint32_t j = 1; j <= L; ++j) ops.optimal_phase((t + L - j) % L, W);
  };
  H.q = [&](std::uint32_t t, const std::vector<double>& Q) {
    // max over the free part (Eq. 11), by digits
    auto sel = [&](std::uint32_t u, const std::vector<double>& Qu, std::span<double> Wu) {
      const std::uint32_t X = d.fixed_count(u), F = d.free_count(u);
      for (std::size_t i = 0; i < Wu.size(); ++i) {
        double best = -INFINITY;
        for (std::uint32_t f = 0; f < F; ++f)
          best = std::max(best, Qu[(i / X) * A + d.compose(u, static_cast<std::uint32_t>(i % X), f)]);
        Wu[i] = best;
      }
    };
    return on_q(ops, t, Q, sel, [&](std::uint32_t u, ValueTables& W) { ops.optimal_phase(u, W); });
  };
  for (int rep = 0; rep < 3; ++rep)
    check_contraction(m, ops, H, std::pow(m.discount, L), "gamma^L", rng, tally);
}

// Twice the cycles Theorem 1's rate needs from zero tables to a certified bound of `tolerance`:
// the error starts below B0 = max|R| / (1 - gamma) + 1 and shrinks by gamma^L per cycle, and the
// bound is at most 2 gamma^L / (1 - gamma^L) times the error before the cycle. A correct
// evaluation stops within it (at the tolerance or at the precision limit); a faulty operator
// that does not contract stops at it, with status sweep_limit, instead of running a million.
std::uint64_t theorem1_sweeps(const Model& m, double tolerance) {
  const double gL = std::pow(m.discount, m.period());
  if (!(gL > 0.0)) return 10;
  const double b0 = max_abs(m.reward) / (1.0 - m.discount) + 1.0;
  const double k = std::log(tolerance * (1.0 - gL) / (2.0 * b0)) / std::log(gL) + 1.0;
  return static_cast<std::uint64_t>(std::min(2.0 * std::max(k, 1.0) + 10.0, 1e6));
}

apsolve::SolveOptions single_thread(const Model& m, double tolerance, apsolve::Evaluation method) {
  apsolve::SolveOptions o;
  o.limits.tolerance = tolerance;
  o.evaluation = method;
  o.limits.threads = 1;
  o.limits.max_sweeps = theorem1_sweeps(m, tolerance);
  return o;
}

// Evaluation to a tight target; precision_limit is fine (the bound is still certified).
apsolve::EvaluationStep evaluate(const PhaseOperators& ops, const PeriodicPolicy& pi, ValueTables& W,
                                 apsolve::Evaluation method, double tolerance, Tally& tally) {
  W = ops.layout().zero_tables();
  const auto step = apsolve::evaluate_in_place(ops, pi, W, method, tolerance, theorem1_sweeps(ops.model(), tolerance), nullptr);
  const bool ok = step.status == apsolve::Status::converged || step.status == apsolve::Status::precision_limit;
  tally.check(ok, ok ? -INFINITY : INFINITY, [&] {  // a status has no margin
    return fmt::format("evaluate_in_place ({}) stopped with '{}'", apsolve::to_string(method),
                       apsolve::to_string(step.status));
  });
  return step;
}

void corollary1(const Model& m, std::mt19937_64& rng, const Context& ctx, Tally& tally) {
  const ref::Digits d(m);
  const auto owned = ctx.operators(m);
  const PhaseOperators& ops = *owned;
  if (!follows_schedule(ops, d, tally)) return;
  const std::uint32_t L = m.period(), S = m.num_states(), A = m.num_actions();
  std::vector<std::uint32_t> stationary(S);
  for (auto& a : stationary) a = static_cast<std::uint32_t>(apsolve::uniform_below(rng, A));
  std::vector<PeriodicPolicy> policies{ref::initial_policy(m, d), ref::random_policy(m, d, rng),
                                       ref::random_policy(m, d, rng), ref::stationary_policy(m, d, stationary)};
  std::vector<double> Q;
  for (const PeriodicPolicy& pi : policies) {
    // Eq. 7 independently: the policy's value on the chain (phase, state, previous action).
    const auto chain = ref::chain_values(m, d, L, ref::deterministic_rule(pi, d));
    if (!chain) tally.count("chain comparisons skipped (too large)");
    for (auto method : {apsolve::Evaluation::sweeps, apsolve::Evaluation::direct, apsolve::Evaluation::krylov}) {
      ValueTables W;
      const auto step = evaluate(ops, pi, W, method, 1e-10, tally);
      // evaluate_policy is this computation from zero tables: its tables are these, bit for bit.
      const auto ev = apsolve::evaluate_policy(ops, pi, apsolve::evaluation_options(single_thread(m, 1e-10, method)));
      tally.check(ev.tables == W, ev.tables == W ? -INFINITY : INFINITY, [&] {
        return fmt::format("{}: evaluate_policy's tables differ from evaluate_in_place's", apsolve::to_string(method));
      });
      const double scale = tables_max(W);
      for (std::uint32_t t = 0; t < L; ++t) {
        ops.q_table(t, W, Q);
        const std::uint32_t X = d.fixed_count(t);
        const double allowed = (1 + m.discount) * step.table_bound + slack(scale);
        for (std::uint32_t i = 0; i < W[t].size(); ++i) {
          const double gap = std::abs(W[t][i] - Q[(i / X) * A + pi.actions[t][i]]);
          tally.check(gap <= allowed, gap / allowed, [&] {
            return fmt::format("{}: W_{}[{}] = {:.17g} but select(T_{} W_{}) = {:.17g} (allowed {:.3g})",
                               apsolve::to_string(method), t, i, W[t][i], t, (t + 1) % L,
                               Q[(i / X) * A + pi.actions[t][i]], allowed);
          });
        }
        if (!chain) continue;
        for (std::uint32_t s = 0; s < S; ++s)
          for (std::uint32_t prev = 0; prev < A; ++prev) {
            const double w = W[t][s * X + d.fixed_index(t, prev)], v = chain->at(t, s, prev);
            const double ok = step.table_bound + chain->error + slack(scale);
            tally.check(std::abs(w - v) <= ok, std::abs(w - v) / ok, [&] {
              return fmt::format("{}: W_{}(s={}, prev={}) = {:.17g}, exact chain value {:.17g} (allowed {:.3g})",
                                 apsolve::to_string(method), t, s, prev, w, v, ok);
            });
          }
      }
    }
  }
}

void lemma1(const Model& m, std::mt19937_64& rng, const Context& ctx, Tally& tally) {
  const ref::Digits d(m);
  const auto owned = ctx.operators(m);
  const PhaseOperators& ops = *owned;
  if (!follows_schedule(ops, d, tally)) return;
  const std::uint32_t L = m.period(), S = m.num_states(), A = m.num_actions();
  const std::uint64_t SA = std::uint64_t{S} * A;
  for (int p = 0; p < 2; ++p) {
    const PeriodicPolicy pi = ref::random_policy(m, d, rng);
    const std::vector<double> Q = random_vector(SA, rng, -5.0, 5.0);
    for (std::uint32_t t = 0; t < L; ++t)
      for (std::uint32_t k = 1; k <= 3; ++k) {
        // T_t ... T_{t+k-1} Q: select Q at phase t+k, k-1 evaluation backups, then q_table.
        ValueTables W = ops.layout().zero_tables();
        const std::uint32_t u = (t + k) % L, X = d.fixed_count(u);
        for (std::size_t i = 0; i < W[u].size(); ++i) W[u][i] = Q[(i / X) * A + pi.actions[u][i]];
        for (std::uint32_t j = k - 1; j >= 1; --j) ops.evaluate_phase((t + j) % L, pi, W);
        std::vector<double> lib;
        ops.q_table(t, W, lib);
        const double allowed = slack(max_abs(Q) + k * max_abs(m.reward));
        for (std::uint32_t s = 0; s < S; ++s)
          for (std::uint32_t a = 0; a < A; ++a) {
            const double exact = ref::trajectory_expectation(m, d, pi, t, s, a, k, Q);
            const double gap = std::abs(lib[s * A + a] - exact);
            tally.check(gap <= allowed, gap / allowed, [&] {
              return fmt::format("k = {} from phase {}: composed operators give {:.17g} at (s={}, a={}), "
                                 "the trajectory expectation {:.17g}", k, t, lib[s * A + a], s, a, exact);
            });
          }
      }
  }
}

// Q_t(s, a) = R(s, a) + gamma sum_s' P(s'|s, a) W_{t+1}[s', fixed part of a at t+1], by digits.
double reference_q(const Model& m, const ref::Digits& d, const ValueTables& W, std::uint32_t t,
                   std::uint32_t s, std::uint32_t a) {
  const std::uint32_t u = (t + 1) % d.L, X = d.fixed_count(u), x = d.fixed_index(u, a);
  const std::uint64_t r = std::uint64_t{s} * d.A + a;
  return m.reward[r] + m.discount * ref::row_dot(m, r, W[u], X, x);
}

void theorem2(const Model& m, std::mt19937_64& rng, const Context& ctx, Tally& tally) {
  const ref::Digits d(m);
  const auto owned = ctx.operators(m);
  const PhaseOperators& ops = *owned;
  if (!follows_schedule(ops, d, tally)) return;
  const std::uint32_t L = m.period();
  const double g = m.discount;
  std::vector<double> Q1, Q2;
  for (int start = 0; start < 4; ++start) {
    const bool fused = start % 2 == 1;  // AP-PI's pass, or improve_phase over one W (AP-VI's greedy step)
    PeriodicPolicy pi = ref::random_policy(m, d, rng);
    ValueTables W;
    auto step = evaluate(ops, pi, W, apsolve::Evaluation::direct, 1e-11, tally);
    for (int iteration = 0; iteration < 4; ++iteration) {
      // AP-PI's improvement pass (improve_optimal_phase, t = L-1 .. 0): it writes U = G* W and
      // phase t chooses for T_t R_{t+1}, R the tables it read (W_0, then the pass's U_1 ..).
      PeriodicPolicy next = pi;
      ValueTables R = W;
      std::uint64_t changed = 0;
      for (std::uint32_t t = L; t-- > 0;)
        changed += (fused ? ops.improve_optimal_phase(t, R, next, 0.0) : ops.improve_phase(t, W, next, 0.0)).changed;
      std::copy(W[0].begin(), W[0].end(), R[0].begin());
      tally.count("improvement steps");
      // Eq. 8 by the reference: each new entry is greedy for T_t R_{t+1}; gain[t][i] is what it
      // promises over the incumbent's W (0 where the incumbent was greedy for exact tables).
      std::vector<std::vector<double>> gain(L);
      for (std::uint32_t t = 0; t < L; ++t) {
        const std::uint32_t X = d.fixed_count(t), F = d.free_count(t);
        for (std::uint32_t i = 0; i < W[t].size(); ++i) {
          const std::uint32_t s = i / X, x = i % X;
          double best = -INFINITY;
          for (std::uint32_t f = 0; f < F; ++f) best = std::max(best, reference_q(m, d, R, t, s, d.compose(t, x, f)));
          const double got = reference_q(m, d, R, t, s, next.actions[t][i]);
          const double allowed = slack(best);
          tally.check(best - got <= allowed, (best - got) / allowed, [&] {
            return fmt::format("step {}: the improved entry ({}, {}) has Q = {:.17g}, the greedy one {:.17g}",
                               iteration + 1, t, i, got, best);
          });
          gain[t].push_back(got - W[t][i]);
        }
      }
      if (changed == 0) break;
      ValueTables W2;
      const auto step2 = evaluate(ops, next, W2, apsolve::Evaluation::direct, 1e-11, tally);
      // Greedy on tables within eps of exact loses at most 2 gamma eps / (1 - gamma).
      const double eps = step.table_bound, eps2 = step2.table_bound;
      const double loss = eps + eps2 + 2 * g * eps / (1 - g);
      const double scale = std::max(tables_max(W), tables_max(W2));
      for (std::uint32_t t = 0; t < L; ++t) {
        const double allowed = loss + slack(scale);
        for (std::size_t i = 0; i < W[t].size(); ++i) {
          const double drop = W[t][i] - W2[t][i];
          tally.check(drop <= allowed, drop / allowed, [&] {
            return fmt::format("step {}: W_{}[{}] = {:.17g} before, {:.17g} after (allowed drop {:.3g})",
                               iteration + 1, t, i, W[t][i], W2[t][i], allowed);
          });
          // Strict where the incumbent was not greedy: the entry gains at least its promise.
          if (gain[t][i] > allowed) {
            const double short_of = W[t][i] + gain[t][i] - W2[t][i];
            tally.check(short_of <= allowed, short_of / allowed, [&] {
              return fmt::format("step {}: W_{}[{}] rose by {:.3g}, its greedy action promised {:.3g}",
                                 iteration + 1, t, i, W2[t][i] - W[t][i], gain[t][i]);
            });
          }
        }
        // The theorem's own form: Q_t^new(s, a) >= Q_t(s, a) for every action.
        ops.q_table(t, W, Q1);
        ops.q_table(t, W2, Q2);
        const double q_allowed = g * loss + slack(scale);
        for (std::size_t i = 0; i < Q1.size(); ++i) {
          const double drop = Q1[i] - Q2[i];
          tally.check(drop <= q_allowed, drop / q_allowed, [&] {
            return fmt::format("step {}: Q_{}[{}] = {:.17g} before, {:.17g} after (allowed drop {:.3g})",
                               iteration + 1, t, i, Q1[i], Q2[i], q_allowed);
          });
        }
      }
      pi = std::move(next);
      W = std::move(W2);
      step = step2;
    }
  }
}

// The complexity remark after Eq. 8, on the work the library counts in its own loops
// (SweepStats per phase call, WorkCounts per solve): per phase O(|S||A|) candidates and at
// most nnz entries, and AP-PI's work linear in L (L phases per sweep and per improvement).
void complexity(const Model& m, std::mt19937_64& rng, const Context& ctx, Tally& tally) {
  const ref::Digits d(m);
  const auto owned = ctx.operators(m);
  const PhaseOperators& ops = *owned;
  if (!follows_schedule(ops, d, tally)) return;
  const auto& P = m.transitions;
  const std::uint32_t L = m.period(), S = m.num_states(), A = m.num_actions();
  const double nnz = double(P.nnz()), SA = double(S) * A;
  // count == formula (or count <= bound): margin = count / formula.
  auto count = [&](double measured, double formula, bool exact, const std::string& what) {
    const bool ok = exact ? measured == formula : measured <= formula;
    const double margin = formula == 0 ? (measured == 0 ? 1.0 : INFINITY) : measured / formula;
    tally.check(ok, margin, [&] { return fmt::format("{}: counted {}, formula {}", what, measured, formula); });
  };
  auto row_nnz = [&](std::uint64_t r) { return double(P.row_start()[r + 1] - P.row_start()[r]); };
  double min_row = INFINITY, max_row = 0.0;
  for (std::uint64_t r = 0; r < P.num_rows(); ++r) min_row = std::min(min_row, row_nnz(r)), max_row = std::max(max_row, row_nnz(r));
  const PeriodicPolicy pi = ref::random_policy(m, d, rng);
  ValueTables evaluated;
  evaluate(ops, pi, evaluated, apsolve::Evaluation::direct, 1e-11, tally);
  ValueTables noise = ops.layout().zero_tables();
  for (auto table : noise) std::ranges::copy(random_vector(table.size(), rng, -1.0, 1.0), table.begin());
  std::vector<double> Q;
  double cycle_rows = 0.0;  // sum_t |S| X_t: the rows one evaluation cycle backs up
  for (std::uint32_t t = 0; t < L; ++t) {
    const std::string at = fmt::format("phase {}", t);
    const std::uint32_t X = d.fixed_count(t);
    cycle_rows += double(S) * X;
    double selected = 0.0;  // the checker's own sum over the rows the policy selects
    for (std::uint32_t s = 0; s < S; ++s)
      for (std::uint32_t x = 0; x < X; ++x) selected += row_nnz(m.row(s, pi.actions[t][s * X + x]));
    ValueTables W = noise;
    const apsolve::SweepStats ev = ops.evaluate_phase(t, pi, W);
    count(double(ev.entries), selected, true, at + ": an evaluation backup reads the |S| X_t selected rows' entries");
    count(double(ev.entries), nnz, false, at + ": an evaluation backup reads at most nnz entries");
    count(double(ev.candidates), 0.0, true, at + ": an evaluation backup compares no candidates");
    const apsolve::SweepStats op = ops.optimal_phase(t, W);
    count(double(op.entries), nnz, true, at + ": an optimality backup reads every entry once (nnz)");
    count(double(op.candidates), SA, true, at + ": an optimality backup compares |S| X_t F_t = |S||A| candidates");
    const auto& tables = ops.phase_tables(t);
    count(double(tables.fixed_count), double(X), true, at + ": X_t (library) vs digit count");
    count(double(tables.free_count), double(d.free_count(t)), true, at + ": F_t (library) vs digit count");
    for (const ValueTables* Wp : {&evaluated, &noise}) {
      PeriodicPolicy factored = pi, plain = pi;
      const apsolve::SweepStats fi = ops.improve_phase(t, *Wp, factored, 0.0, false);
      const apsolve::SweepStats pl = ops.improve_phase_plain(t, *Wp, plain);
      count(double(fi.entries), nnz, true, at + ": factored improvement reads every entry once (nnz)");
      count(double(fi.candidates), SA, true, at + ": factored improvement (Eq. 8) compares |S||A| candidates");
      count(double(pl.candidates), SA * A, true, at + ": plain Eq. 8 compares |S||A|^2 candidates");
      const bool same = factored.actions[t] == plain.actions[t];
      tally.check(same, same ? 1.0 : INFINITY,
                  [&] { return at + ": improve_phase and improve_phase_plain chose different policies"; });
      // Eq. 8 by hand: every previous action against every proposal, first maximum wins.
      ops.q_table(t, *Wp, Q);
      std::uint64_t mismatches = 0;
      for (std::uint32_t s = 0; s < S; ++s)
        for (std::uint32_t prev = 0; prev < A; ++prev) {
          std::uint32_t chosen = 0;
          double best = -INFINITY;
          for (std::uint32_t proposed = 0; proposed < A; ++proposed) {
            const std::uint32_t a = d.project(t, prev, proposed);
            if (Q[std::uint64_t{s} * A + a] > best) best = Q[std::uint64_t{s} * A + a], chosen = a;
          }
          mismatches += plain.actions[t][s * X + d.fixed_index(t, prev)] != chosen;
        }
      tally.check(mismatches == 0, mismatches == 0 ? 1.0 : INFINITY, [&] {
        return fmt::format("{}: {} entries of improve_phase_plain differ from Eq. 8 by hand", at, mismatches);
      });
    }
  }
  // Whole solves: the work each reports against its own iteration and sweep counts.
  apsolve::SolveOptions o;
  o.limits.tolerance = 1e-8;
  o.evaluation = apsolve::Evaluation::sweeps;
  o.limits.threads = 1;
  o.limits.max_iterations = 500;
  o.limits.max_sweeps = 200000;
  const apsolve::SolveResult pi_r = apsolve::solve_ap_pi(ops, o);
  const apsolve::WorkCounts& w = pi_r.work;
  const double it = double(pi_r.outcome.iterations), sw = double(pi_r.outcome.sweeps);
  count(double(w.improvement_phases), it * L, true, "AP-PI: L improvement phases per iteration");
  count(double(w.evaluation_phases), sw * L, true, "AP-PI: L evaluation phases per sweep");
  // The last improvement pass is the certificate's optimality cycle; certify runs its own only
  // where the loop ends otherwise.
  if (pi_r.outcome.converged())
    count(double(w.optimal_phases), 0.0, true, "AP-PI: converged on its improvement pass's certificate, no cycle of its own");
  count(double(w.optimal_phases), double(L), false, "AP-PI: at most one certifying cycle");
  count(double(w.optimal_phases % L), 0.0, true, "AP-PI: certifying cycles are whole");
  // Action elimination skips what it proved suboptimal; read and skipped make up the whole.
  count(double(w.improvement_entries + w.eliminated_entries), double(w.improvement_phases) * nnz, true,
        "AP-PI: nnz entries per improvement phase, read or eliminated");
  count(double(w.optimal_entries), double(w.optimal_phases) * nnz, true, "AP-PI: nnz entries per optimality phase");
  count(double(w.candidates + w.eliminated_candidates), double(w.improvement_phases + w.optimal_phases) * SA, true,
        "AP-PI: |S||A| candidates per improvement or optimality phase, compared or eliminated");
  count(double(w.improvement_candidates), double(w.candidates) - double(w.optimal_phases) * SA, true,
        "AP-PI: the improvement's candidates are the total less the optimality phases'");
  count(double(w.evaluation_entries), sw * cycle_rows * max_row, false,
        "AP-PI: evaluation entries at most sweeps x sum_t |S| X_t x longest row");
  count(sw * cycle_rows * min_row, double(w.evaluation_entries), false,
        "AP-PI: evaluation entries at least sweeps x sum_t |S| X_t x shortest row");
  o.limits.max_iterations = 200000;
  o.evaluation = apsolve::Evaluation::automatic;  // AP-VI has no evaluation to choose
  const apsolve::SolveResult vi = apsolve::solve_ap_vi(ops, o);
  const double vit = double(vi.outcome.iterations);
  count(double(vi.work.optimal_phases), (vit == 0 ? 1 : vit) * L, true, "AP-VI: L optimality phases per iteration");
  count(double(vi.work.improvement_phases), double(L), true, "AP-VI: one greedy policy extraction (L phases)");
  count(double(vi.work.evaluation_phases), 0.0, true, "AP-VI: no evaluation");
  count(double(vi.work.candidates), double(vi.work.optimal_phases + vi.work.improvement_phases) * SA, true,
        "AP-VI: |S||A| candidates per phase");
}

}  // namespace

std::vector<Property> operator_properties() {
  return {
      {"Theorem 1", "H_t^pi is a gamma^L-contraction: ||H W1 - H W2|| / ||W1 - W2|| <= gamma^L",
       Scope::family, theorem1},
      {"Corollary 1", "evaluated tables satisfy W_t = select(T_t W_{t+1}) and equal Eq. 7's values",
       Scope::family, corollary1},
      {"Lemma 1", "k-fold T_t...T_{t+k-1} Q equals the expectation over all k-step trajectories",
       Scope::family, lemma1},
      {"Theorem 2", "improvement (Eq. 8; AP-PI's fused pass and improve_phase) on exact tables never lowers any W_t or Q_t entry",
       Scope::family, theorem2},
      {"Lemma 2", "H*_t is a gamma^L-contraction: ||H* W1 - H* W2|| / ||W1 - W2|| <= gamma^L",
       Scope::family, lemma2},
      {"Remark (complexity)", "the work the library counts: nnz entries and |S||A| candidates per phase, L phases per sweep and improvement; factored = plain",
       Scope::family, complexity},
  };
}

}  // namespace proofs
