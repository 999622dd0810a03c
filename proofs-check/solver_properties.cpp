// Properties of what the solvers hand back, judged only by the reference (tests/reference):
// the policies AP-PI and AP-VI return (Theorem 3 for every phase, state and previous
// action, App. D's execution rule), and the direct and Krylov solves of Eq. 7 on their own,
// before any certifying sweep could repair them.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "apsolve/operators.hpp"
#include "apsolve/request.hpp"
#include "apsolve/solvers.hpp"
#include "properties.hpp"
#include "reference.hpp"

namespace proofs {

using apsolve::Evaluation;
using apsolve::Model;
using apsolve::PeriodicPolicy;

namespace {

apsolve::SolveOptions options(double tolerance, Evaluation method) {
  apsolve::SolveOptions o;
  o.limits.tolerance = tolerance;
  o.evaluation = method;
  o.limits.threads = 1;
  o.limits.max_iterations = 500;  // a faulty solver that never settles ends here, as a violation
  o.limits.max_sweeps = 200000;
  return o;
}

// Theorem 3 claims Q_t(s, a) for every t and a, so the returned policy must be optimal at every
// node (t, s, prev) of the augmented MDP, reachable or not. A policy greedy within e on tables
// within e of exact loses at most 3e / (1 - gamma) per node (e per step, discounted), where
// e bounds the solver's tables: error_bound / gamma^L for AP-VI (its bound is for the tables
// after the cycle's last phase) and twice the tolerance for AP-PI (its evaluation's target).
void returned_policies(const Model& m, std::mt19937_64&, const Context& ctx, Tally& tally) {
  const ref::Digits d(m);
  const ref::Optimum opt = ref::augmented_optimum(m, d);
  const std::uint32_t L = d.L, S = m.num_states(), A = d.A;
  const double g = m.discount, gL = std::pow(g, L);
  auto judge = [&](const std::string& name, const apsolve::SolveResult& r, double table_error) {
    const bool finished = r.outcome.converged() || r.outcome.status == apsolve::Status::precision_limit;
    tally.check(finished, finished ? -INFINITY : INFINITY,
                [&] { return fmt::format("{} stopped with '{}'", name, apsolve::to_string(r.outcome.status)); });
    try {
      apsolve::TableLayout(m.schedule, m.num_states()).check(r.policy);
    } catch (const std::exception& e) {
      tally.check(false, INFINITY, [&] { return fmt::format("{}: its policy is not in Pi_L: {}", name, e.what()); });
      return;
    }
    const auto chain = ref::chain_values(m, d, L, ref::deterministic_rule(r.policy, d));
    if (!chain) {
      tally.count("policies not evaluated (chain too large)");
      return;
    }
    tally.count("policies evaluated on the chain");
    for (std::uint32_t t = 0; t < L; ++t)
      for (std::uint32_t s = 0; s < S; ++s)
        for (std::uint32_t prev = 0; prev < (t == 0 ? 1u : A); ++prev) {
          const double best = opt.at(t, s, prev), got = chain->at(t, s, prev);
          const double allowed = 3.0 * table_error / (1.0 - g) + opt.bound + chain->error + slack(best);
          const double loss = best - got;
          tally.check(std::abs(loss) <= allowed, std::abs(loss) / allowed, [&] {
            return fmt::format("{}: its policy's exact value at (t={}, s={}, prev={}) is {:.17g}, "
                               "the optimum {:.17g} (allowed {:.3g})", name, t, s, prev, got, best, allowed);
          });
        }
  };
  const double tol = 1e-9;
  for (Evaluation e : {Evaluation::sweeps, Evaluation::direct, Evaluation::krylov}) {
    const apsolve::SolveResult r = apsolve::solve_ap_pi(*ctx.operators(m), options(tol, e));
    // Judged against the tolerance asked for, not the solver's own bound: a large but valid
    // bound (a solver that stops at 'precision limit' far from the optimum) must not pass.
    judge(fmt::format("AP-PI/{}", apsolve::to_string(e)), r, 2 * tol);
  }
  auto vo = options(tol, Evaluation::automatic);  // AP-VI has no evaluation to choose
  vo.limits.max_iterations = 200000;  // AP-VI's cycles are cheap, and at gamma = 0.99 it needs thousands
  const apsolve::SolveResult vi = apsolve::solve_ap_vi(*ctx.operators(m), vo);
  // gamma^L below 1e-3: the tables after one cycle are within round-off of exact; use the
  // tolerance as their error rather than dividing by a tiny modulus.
  judge("AP-VI", vi, gL > 1e-3 ? vi.outcome.error_bound / gL : vi.outcome.error_bound + tol);
}

// The direct (UMFPACK) and Krylov (BiCGSTAB) solves of the cyclic system, with a sweep budget
// of 0 so that no certifying sweep runs: the tables must already be Eq. 7's values. Direct is
// exact up to rounding times the condition number (1 + gamma) / (1 - gamma); BiCGSTAB is asked
// for ||r|| <= 1e-12 ||b|| at least, so its error is within 1e-9 relative even if it stalls a
// little (the solver's own sweeps are what certify it, so this is a loose sanity bound).
void evaluation_solves(const Model& m, std::mt19937_64& rng, const Context& ctx, Tally& tally) {
  const ref::Digits d(m);
  const auto owned = ctx.operators(m);
  const apsolve::PhaseOperators& ops = *owned;
  if (!follows_schedule(ops, d, tally)) return;
  const std::uint32_t L = d.L, S = m.num_states(), A = d.A;
  for (int k = 0; k < 2; ++k) {
    const PeriodicPolicy pi = k == 0 ? ref::initial_policy(m, d) : ref::random_policy(m, d, rng);
    const auto chain = ref::chain_values(m, d, L, ref::deterministic_rule(pi, d));
    if (!chain) {
      tally.count("solves skipped (chain too large)");
      return;
    }
    double scale = 0.0;
    for (double v : chain->v) scale = std::max(scale, std::abs(v));
    for (Evaluation e : {Evaluation::direct, Evaluation::krylov}) {
      apsolve::ValueTables W = ops.layout().zero_tables();
      try {
        apsolve::evaluate_in_place(ops, pi, W, e, 1e-10, 0, nullptr);
      } catch (const std::exception& ex) {
        tally.check(false, INFINITY, [&] { return fmt::format("{} solve failed: {}", apsolve::to_string(e), ex.what()); });
        continue;
      }
      const double rel = e == Evaluation::direct ? 1e-10 * (1.0 + m.discount) / (1.0 - m.discount) : 1e-9;
      const double allowed = rel * (1.0 + scale) / (1.0 - m.discount) + chain->error;
      for (std::uint32_t t = 0; t < L; ++t) {
        const std::uint32_t X = d.fixed_count(t);
        for (std::uint32_t s = 0; s < S; ++s)
          for (std::uint32_t prev = 0; prev < (t == 0 ? 1u : A); ++prev) {
            const std::uint64_t i = std::uint64_t{s} * X + d.fixed_index(t, prev);
            const double w = i < W[t].size() ? W[t][i] : NAN, v = chain->at(t, s, prev);
            tally.check(std::abs(w - v) <= allowed, std::abs(w - v) / allowed, [&] {
              return fmt::format("{} solve alone: W_{}(s={}, prev={}) = {:.17g}, exact {:.17g} (allowed {:.3g})",
                                 apsolve::to_string(e), t, s, prev, w, v, allowed);
            });
          }
      }
    }
  }
}

// The parallel path of the sweeps (nnz >= 2^15, threads > 1) must compute what one thread
// computes, bit for bit: every state's backup reads only the other phase's table (or a snapshot
// when L = 1), so the split over threads cannot change a value. And the result is the optimum.
// These runs use the library's own operators (a --mutant is single-threaded by construction).
void parallel_sweeps(const Model& m, std::mt19937_64& rng, const Context&, Tally& tally) {
  const ref::Digits d(m);
  const PeriodicPolicy pi = ref::random_policy(m, d, rng);
  auto with = [](unsigned threads, double tol, Evaluation e = Evaluation::sweeps) {
    apsolve::SolveOptions o = options(tol, e);
    o.limits.threads = threads, o.limits.max_iterations = 1000;  // AP-VI needs ~40 cycles here; a faulty AP-PI ends early
    return o;
  };
  const auto ev1 = apsolve::evaluate_policy(m, pi, apsolve::evaluation_options(with(1, 1e-8)));
  const auto pi1 = apsolve::solve_ap_pi(m, with(1, 1e-6));
  const auto vi1 = apsolve::solve_ap_vi(m, with(1, 1e-6, Evaluation::automatic));
  for (unsigned threads : {2u, 3u}) {
    const auto ev = apsolve::evaluate_policy(m, pi, apsolve::evaluation_options(with(threads, 1e-8)));
    const auto r = apsolve::solve_ap_pi(m, with(threads, 1e-6));
    const auto vi = apsolve::solve_ap_vi(m, with(threads, 1e-6, Evaluation::automatic));
    auto same = [&](bool ok, const char* what) {
      tally.check(ok, ok ? -INFINITY : INFINITY,
                  [&] { return fmt::format("{} threads: {} differs from one thread's", threads, what); });
    };
    same(ev.tables == ev1.tables && ev.outcome.sweeps == ev1.outcome.sweeps, "evaluate_policy's tables");
    same(r.values == pi1.values && r.policy.actions == pi1.policy.actions, "AP-PI's values or policy");
    same(vi.values == vi1.values && vi.policy.actions == vi1.policy.actions, "AP-VI's values or policy");
  }
  const ref::Optimum opt = ref::augmented_optimum(m, d);
  for (const auto* r : {&pi1, &vi1})
    for (std::uint32_t s = 0; s < m.num_states(); ++s) {
      const double vs = opt.at(0, s, 0), allowed = r->outcome.error_bound + opt.bound0 + slack(vs);
      tally.check(std::abs(r->values[s] - vs) <= allowed, std::abs(r->values[s] - vs) / allowed, [&] {
        return fmt::format("{}: V({}) = {:.17g}, optimum {:.17g} (bound {:.3g})", r->method, s, r->values[s], vs,
                           r->outcome.error_bound);
      });
    }
}

// The library's policy constructors against the reference's (built by digits): Algorithm 1's
// pi^0, a stationary policy under persistence, and the operators' own pi^0 and random policies
// (whose free parts are random, so only their fixed parts can be compared).
void policy_constructors(const Model& m, std::mt19937_64& rng, const Context& ctx, Tally& tally) {
  const ref::Digits d(m);
  const auto owned = ctx.operators(m);
  std::vector<std::uint32_t> actions(m.num_states());
  for (auto& a : actions) a = static_cast<std::uint32_t>(apsolve::uniform_below(rng, d.A));
  auto same = [&](const PeriodicPolicy& got, const PeriodicPolicy& want, const char* what) {
    const bool ok = got.actions == want.actions;
    tally.check(ok, ok ? -INFINITY : INFINITY, [&] { return fmt::format("{} differs from the reference's", what); });
  };
  same(apsolve::TableLayout(m.schedule, m.num_states()).initial_policy(), ref::initial_policy(m, d), "initial_policy");
  same(owned->layout().initial_policy(), ref::initial_policy(m, d), "PhaseOperators::initial_policy");
  same(apsolve::stationary_policy(m.schedule, actions), ref::stationary_policy(m, d, actions), "stationary_policy");
  const PeriodicPolicy random = owned->layout().random_policy(rng());
  bool shaped = random.actions.size() == d.L;
  for (std::uint32_t t = 0; shaped && t < d.L; ++t) {
    const std::uint32_t X = d.fixed_count(t);
    shaped = random.actions[t].size() == std::uint64_t{m.num_states()} * X;
    for (std::uint64_t i = 0; shaped && i < random.actions[t].size(); ++i)
      shaped = random.actions[t][i] < d.A && d.fixed_index(t, random.actions[t][i]) == i % X;
  }
  tally.check(shaped, shaped ? -INFINITY : INFINITY,
              [&] { return std::string("PhaseOperators::random_policy changes a factor that is not free"); });
}

// The front door (apsolve/request.hpp) is the path every face takes: its answers must be the
// solvers' own, bit for bit, and AP-PI's and AP-VI's bounds must contain the reference optimum.
void front_door(const Model& m, std::mt19937_64&, const Context&, Tally& tally) {
  const ref::Digits d(m);
  const ref::Optimum opt = ref::augmented_optimum(m, d);
  for (const char* method : {"ap-pi", "ap-vi"}) {
    apsolve::Request request;
    request.method = method;
    request.limits.threads = 1;
    request.limits.tolerance = 1e-9;
    request.limits.max_iterations = 500;  // as above: a faulty kernel that never certifies ends here
    request.limits.max_sweeps = 200000;
    const apsolve::Answer a = apsolve::solve(m, request);
    const apsolve::SolveResult direct = request.method == "ap-pi" ? apsolve::solve_ap_pi(m, apsolve::solve_options(request))
                                                                  : apsolve::solve_ap_vi(m, apsolve::solve_options(request));
    const bool same = a.solution.values == direct.values && a.solution.policy.actions == direct.policy.actions &&
                      a.outcome.error_bound == direct.outcome.error_bound && a.outcome.sweeps == direct.outcome.sweeps &&
                      a.solution.error_bound == direct.outcome.error_bound;
    tally.check(same, same ? -INFINITY : INFINITY,
                [&] { return fmt::format("{}: the front door's answer differs from the solver's", method); });
    for (std::uint32_t s = 0; s < m.num_states(); ++s) {
      const double vs = opt.at(0, s, 0), allowed = a.outcome.error_bound + opt.bound0 + slack(vs);
      const double err = std::abs(a.solution.values[s] - vs);
      tally.check(err <= allowed, err / allowed, [&] {
        return fmt::format("{} via the front door: V({}) = {:.17g}, optimum {:.17g} (bound {:.3g})", method, s,
                           a.solution.values[s], vs, a.outcome.error_bound);
      });
    }
  }
}

// Action elimination (docs/algorithms.md): every candidate AP-PI eliminated (tolerances 1e-9
// and 1e-4, each evaluation) is strictly below the optimum of its entry, Q*_t(s, a) <
// W*_t(s, x(a)), by the reference's value iteration; with elimination on, the values match the
// optimum within the bound as with it off; every improvement phase reads or skips each entry
// and candidate exactly once. The number eliminated is counted (a property that eliminated
// nothing anywhere would check nothing: the counts say).
void action_elimination(const Model& m, std::mt19937_64&, const Context& ctx, Tally& tally) {
  const ref::Digits d(m);
  const ref::Optimum opt = ref::augmented_optimum(m, d);
  const std::uint32_t L = d.L, S = m.num_states(), A = d.A, B = (A + 7) / 8;
  const apsolve::TransitionMatrix& P = m.transitions;
  for (const double tol : {1e-9, 1e-4})
    for (Evaluation e : {Evaluation::sweeps, Evaluation::direct, Evaluation::krylov}) {
      const std::string name = fmt::format("AP-PI/{} at {:g}", apsolve::to_string(e), tol);
      apsolve::SolveOptions o = options(tol, e);
      o.elimination = true;
      const apsolve::SolveResult r = apsolve::solve_ap_pi(*ctx.operators(m), o);
      const bool finished = r.outcome.converged() || r.outcome.status == apsolve::Status::precision_limit;
      tally.check(finished, finished ? -INFINITY : INFINITY,
                  [&] { return fmt::format("{} with elimination stopped with '{}'", name, apsolve::to_string(r.outcome.status)); });
      for (std::uint32_t s = 0; s < S; ++s) {
        const double vs = opt.at(0, s, 0), allowed = r.outcome.error_bound + opt.bound0 + slack(vs);
        const double err = std::abs(r.values[s] - vs);
        tally.check(err <= allowed, err / allowed, [&] {
          return fmt::format("{} with elimination: V({}) = {:.17g}, optimum {:.17g} (bound {:.3g})", name, s, r.values[s],
                             vs, r.outcome.error_bound);
        });
      }
      const apsolve::WorkCounts& w = r.work;
      const bool accounted = w.improvement_entries + w.eliminated_entries == w.improvement_phases * P.nnz() &&
                             w.improvement_candidates + w.eliminated_candidates == w.improvement_phases * std::uint64_t{S} * A;
      tally.check(accounted, accounted ? 1.0 : INFINITY, [&] {
        return fmt::format("{}: {} + {} eliminated entries, {} + {} candidates in {} improvement phases of nnz {}", name,
                           w.improvement_entries, w.eliminated_entries, w.improvement_candidates, w.eliminated_candidates,
                           w.improvement_phases, P.nnz());
      });
      if (r.eliminated.size() != L) {
        tally.check(false, INFINITY, [&] { return fmt::format("{}: {} elimination masks for L = {}", name, r.eliminated.size(), L); });
        continue;
      }
      for (std::uint32_t t = 0; t < L; ++t)
        for (std::uint32_t s = 0; s < S; ++s)
          for (std::uint32_t a = 0; a < A; ++a) {
            if (r.eliminated[t].size() != std::uint64_t{S} * B || !(r.eliminated[t][std::uint64_t{s} * B + a / 8] >> (a % 8) & 1))
              continue;
            tally.count("candidates eliminated");
            const std::uint64_t row = std::uint64_t{s} * A + a;
            double acc = 0.0;
            for (std::uint64_t j = P.row_start()[row]; j < P.row_start()[row + 1]; ++j)
              acc += P.value()[j] * opt.at(t + 1, P.column()[j], a);
            const double q = m.reward[row] + m.discount * acc;
            const double best = opt.at(t, s, a);  // W*_t(s, x) for a's own fixed part x
            const double allowed = 2 * opt.bound + slack(best), gap = best - q;
            tally.check(gap > allowed, allowed / std::max(gap, 0.0), [&] {
              return fmt::format("{} eliminated action {} at (t={}, s={}): Q* = {:.17g}, its entry's optimum {:.17g}",
                                 name, a, t, s, q, best);
            });
          }
    }

  // Step 5: the rows a pass skips as not its max or choice change nothing in that pass. Policy
  // iteration with partial evaluations (the tables move by varying amounts between passes),
  // the same operators with and without elimination (never settled: only the pass-local test
  // skips): every phase's policy and change must be the same.
  const std::unique_ptr<apsolve::PhaseOperators> ops = ctx.operators(m);
  apsolve::PhaseOperators::Workspace on = ops->workspace(), off = ops->workspace();
  ops->enable_elimination(on);
  PeriodicPolicy pon = ops->layout().initial_policy(), poff = pon;
  apsolve::ValueTables W = ops->layout().zero_tables();
  for (std::uint64_t pass = 0, cycles = 5; pass < 10; ++pass) {
    cycles = cycles * 13 % 41 + 1;
    for (std::uint64_t k = 0; k < cycles; ++k) ops->evaluation_cycle(poff, W, off);
    for (std::uint32_t t = 0; t < L; ++t) {
      const apsolve::SweepStats a = ops->improve_phase(t, W, pon, 1e-12, true, on);
      const apsolve::SweepStats b = ops->improve_phase(t, W, poff, 1e-12, true, off);
      tally.count("rows skipped by the pass-local test", double(a.eliminated_entries) / double(P.nnz()));
      const bool same = pon.actions[t] == poff.actions[t] && a.change.low == b.change.low && a.change.high == b.change.high;
      tally.check(same, same ? -INFINITY : INFINITY, [&] {
        return fmt::format("pass {} phase {}: skipping {} of {} entries changed the pass (range [{:.17g}, {:.17g}] "
                           "against [{:.17g}, {:.17g}] without)", pass, t, a.eliminated_entries, P.nnz(), a.change.low,
                           a.change.high, b.change.low, b.change.high);
      });
      if (!same) return;
    }
  }
}

}  // namespace

std::vector<Property> solver_properties() {
  return {
      {"Theorem 3 (returned policies)",
       "AP-PI's and AP-VI's policies, evaluated on the chain, are optimal at every (t, s, prev)",
       Scope::family, returned_policies},
      {"Action elimination",
       "every candidate AP-PI eliminates is strictly below its entry's optimum (reference); a pass's skips change nothing in it",
       Scope::family, action_elimination},
      {"Corollary 1 (direct, Krylov)",
       "the direct and Krylov solves alone give Eq. 7's values at every (t, s, prev)", Scope::family,
       evaluation_solves},
      {"Policy constructors", "initial, stationary and random policies equal (or are shaped as) the reference's",
       Scope::family, policy_constructors},
      {"Front door", "apsolve::solve gives the solvers' own answers, and its bounds contain the reference optimum",
       Scope::family, front_door},
      {"Parallel sweeps", "with 2 and 3 threads on models with nnz >= 2^15, the same values and policies as 1 thread",
       Scope::parallel, parallel_sweeps},
  };
}

}  // namespace proofs
