// Properties about optimality (Sec. 3, App. C): Theorem 3 / Corollary 2, Lemma 3, the
// Figure-1 claims of Section 3, and the certified bounds the solvers report. References are
// brute force (ref, tests/reference): value iteration on the augmented MDP, exact chain values,
// enumeration of every deterministic L-periodic policy on tiny models.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "apsolve/baselines.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/solvers.hpp"
#include "properties.hpp"
#include "reference.hpp"

namespace proofs {

using apsolve::Evaluation;
using apsolve::Model;
using apsolve::PeriodicPolicy;

namespace {

constexpr double kEnumerationCap = 5000;  // policies; beyond it the enumeration is skipped

apsolve::SolveOptions options(double tolerance, Evaluation method = Evaluation::sweeps) {
  apsolve::SolveOptions o;
  o.limits.tolerance = tolerance;
  o.evaluation = method;
  o.limits.threads = 1;
  o.limits.max_iterations = 100000;
  o.limits.max_sweeps = 200000;  // a faulty solver (--mutant) that never settles ends here, as a violation
  return o;
}

// AP-PI through the operators under test. On these models it needs a few dozen improvements
// at most; a faulty improvement (--mutant) that cycles is stopped by the cap and then fails
// solver_finished instead of running for minutes.
apsolve::SolveResult solve_pi(const Context& ctx, const Model& m, apsolve::SolveOptions o) {
  o.limits.max_iterations = std::min<std::uint64_t>(o.limits.max_iterations.value_or(500), 500);
  apsolve::SolveResult r = apsolve::solve_ap_pi(*ctx.operators(m), o);
  // The references read the policy in the schedule's layout: one that is not a c-persistent
  // L-periodic policy of this model (a mutant's) is a violation here, not a wild read later.
  apsolve::TableLayout(m.schedule, m.num_states()).check(r.policy);
  return r;
}

// The library's own evaluation: Figure 1 checks it against the chain.
apsolve::EvaluationResult library_value(const Model& m, const PeriodicPolicy& pi) {
  return apsolve::evaluate_policy(m, pi, apsolve::evaluation_options(options(1e-11, Evaluation::direct)));
}

// A policy's exact value from the reference chain (phase 0, where prev does not matter). Only
// when the dense chain is too large does the library's evaluation stand in (counted).
struct Exact {
  std::vector<double> values;
  double objective = 0.0, error_bound = 0.0;
};
Exact exact_value(const Model& m, const ref::Digits& d, const PeriodicPolicy& pi, Tally& tally) {
  Exact e;
  if (const auto c = ref::chain_values(m, d, d.L, ref::deterministic_rule(pi, d))) {
    for (std::uint32_t s = 0; s < m.num_states(); ++s) e.values.push_back(c->at(0, s, 0));
    e.error_bound = c->error;
  } else {
    tally.count("policy values from the library (chain too large for the reference)");
    const apsolve::EvaluationResult ev = library_value(m, pi);
    e.values = ev.values, e.error_bound = ev.outcome.error_bound;
  }
  for (std::uint32_t s = 0; s < m.num_states(); ++s) e.objective += m.initial[s] * e.values[s];
  return e;
}

double objective_of(const Model& m, const std::vector<double>& v) {
  double j = 0.0;
  for (std::size_t s = 0; s < v.size(); ++s) j += m.initial[s] * v[s];
  return j;
}

// Objective from the chain values at t = 0 (every factor free, so prev does not matter).
double chain_objective(const Model& m, const ref::ChainValues& c) {
  double j = 0.0;
  for (std::uint32_t s = 0; s < m.num_states(); ++s) j += m.initial[s] * c.at(0, s, 0);
  return j;
}

bool solver_finished(const apsolve::SolveResult& r) {
  return r.outcome.converged() || r.outcome.status == apsolve::Status::precision_limit;
}

// Stationary stochastic factorized policy executed under persistence: in state s every free
// factor k draws its value from probs[s][k], the fixed ones keep the previous action's.
ref::Rule factorized_rule(const ref::Digits& d, std::vector<std::vector<std::vector<double>>> probs) {
  return [&d, probs = std::move(probs)](std::uint32_t t, std::uint32_t s, std::uint32_t prev, ref::Executed& out) {
    out.clear();
    const auto p = d.split(prev);
    for (std::uint32_t a = 0; a < d.A; ++a) {
      const auto q = d.split(a);
      double w = 1.0;
      for (std::size_t k = 0; k < q.size() && w > 0; ++k)
        w *= d.is_free(k, t) ? probs[s][k][q[k]] : (q[k] == p[k] ? 1.0 : 0.0);
      if (w > 0) out.push_back({a, w});
    }
  };
}

std::vector<std::vector<std::vector<double>>> random_factor_probs(const Model& m, const ref::Digits& d,
                                                                  std::mt19937_64& rng) {
  std::vector<std::vector<std::vector<double>>> probs(m.num_states());
  for (auto& per_state : probs)
    for (std::uint32_t nk : d.n) {
      std::vector<double> w(nk);
      double total = 0.0;
      for (double& x : w) total += (x = std::pow(uniform(rng, 0.0, 1.0), 2.0) + 1e-3);
      for (double& x : w) x /= total;
      per_state.push_back(std::move(w));
    }
  return probs;
}

void theorem3(const Model& m, std::mt19937_64& rng, const Context& ctx, Tally& tally) {
  const ref::Digits d(m);
  const ref::Optimum opt = ref::augmented_optimum(m, d);
  const std::uint32_t L = m.period(), S = m.num_states();
  double appi_objective = 0.0, appi_bound = 0.0;
  for (int variant = 0; variant < 2; ++variant) {
    auto o = options(1e-9);
    if (variant == 1) o.initial_policy_seed = rng();  // Theorem 3: from any pi^0
    const std::string name = variant ? "AP-PI (random pi^0)" : "AP-PI";
    const apsolve::SolveResult r = solve_pi(ctx, m, o);
    tally.check(solver_finished(r), solver_finished(r) ? -INFINITY : INFINITY,
                [&] { return fmt::format("{} stopped with '{}'", name, apsolve::to_string(r.outcome.status)); });
    appi_objective = r.objective, appi_bound = r.outcome.error_bound;
    apsolve::TableLayout(m.schedule, S).check(r.policy);
    const Exact ev = exact_value(m, d, r.policy, tally);
    for (std::uint32_t s = 0; s < S; ++s) {
      const double vs = opt.at(0, s, 0);
      const double allowed = r.outcome.error_bound + opt.bound0 + slack(vs);
      tally.check(std::abs(r.values[s] - vs) <= allowed, std::abs(r.values[s] - vs) / allowed, [&] {
        return fmt::format("{}: V({}) = {:.17g}, augmented-MDP optimum {:.17g} (bound {:.3g})", name, s,
                           r.values[s], vs, r.outcome.error_bound);
      });
      // The returned policy itself is optimal within the solve's tolerance.
      const double allowed_pi = r.outcome.error_bound + o.limits.tolerance + ev.error_bound + opt.bound0 + slack(vs);
      tally.check(std::abs(ev.values[s] - vs) <= allowed_pi, std::abs(ev.values[s] - vs) / allowed_pi, [&] {
        return fmt::format("{}: its policy's exact value at {} is {:.17g}, the optimum {:.17g}", name, s,
                           ev.values[s], vs);
      });
    }
  }

  // Corollary 2 by enumeration: prod_t F_t^(|S| X_t) deterministic L-periodic policies.
  double count = 1.0;
  for (std::uint32_t t = 0; t < L && count <= kEnumerationCap; ++t)
    count *= std::pow(double(d.free_count(t)), double(S) * d.fixed_count(t));
  if (count > kEnumerationCap) {
    tally.count("models with enumeration skipped (> 5000 policies)");
    return;
  }
  tally.count("models enumerated");
  tally.count("policies enumerated", count);
  PeriodicPolicy pi;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> slots;  // (phase, entry) with a choice
  std::vector<std::uint32_t> digit;
  pi.actions.resize(L);
  for (std::uint32_t t = 0; t < L; ++t) {
    pi.actions[t].resize(std::uint64_t{S} * d.fixed_count(t));
    for (std::uint32_t i = 0; i < pi.actions[t].size(); ++i) {
      pi.actions[t][i] = d.compose(t, i % d.fixed_count(t), 0);
      if (d.free_count(t) > 1) slots.push_back({t, i});
    }
  }
  digit.assign(slots.size(), 0);
  double best_objective = -INFINITY, best_error = 0.0;
  std::vector<double> best_value(S, -INFINITY);
  bool one_policy_optimal_everywhere = false;
  for (bool more = true; more;) {
    const Exact ev = exact_value(m, d, pi, tally);
    bool everywhere = true;
    for (std::uint32_t s = 0; s < S; ++s) {
      const double vs = opt.at(0, s, 0), allowed = ev.error_bound + opt.bound0 + slack(vs);
      tally.check(ev.values[s] <= vs + allowed, (ev.values[s] - vs) / allowed, [&] {
        return fmt::format("an enumerated policy: V({}) = {:.17g}, optimum {:.17g} (allowed {:.3g})", s,
                           ev.values[s], vs, allowed);
      });
      best_value[s] = std::max(best_value[s], ev.values[s]);
      everywhere = everywhere && ev.values[s] >= vs - allowed;
    }
    one_policy_optimal_everywhere = one_policy_optimal_everywhere || everywhere;
    if (ev.objective > best_objective) best_objective = ev.objective, best_error = ev.error_bound;
    // next policy: odometer over the free part of every (phase, state, fixed part)
    more = false;
    for (std::size_t j = 0; j < slots.size(); ++j) {
      const auto [t, i] = slots[j];
      const bool wrap = ++digit[j] == d.free_count(t);
      if (wrap) digit[j] = 0;
      pi.actions[t][i] = d.compose(t, i % d.fixed_count(t), digit[j]);
      if (!wrap) { more = true; break; }
    }
  }
  const double allowed = appi_bound + best_error + opt.bound0 + slack(best_objective);
  tally.check(std::abs(best_objective - appi_objective) <= allowed,
              std::abs(best_objective - appi_objective) / allowed, [&] {
                return fmt::format("best of {} enumerated policies: objective {:.17g}, AP-PI {:.17g}",
                                   count, best_objective, appi_objective);
              });
  for (std::uint32_t s = 0; s < S; ++s) {
    const double vs = opt.at(0, s, 0), ok = best_error + opt.bound0 + slack(vs);
    tally.check(best_value[s] >= vs - ok, (vs - best_value[s]) / ok, [&] {
      return fmt::format("best enumerated V({}) = {:.17g}, optimum {:.17g}", s, best_value[s], vs);
    });
  }
  tally.check(one_policy_optimal_everywhere, one_policy_optimal_everywhere ? -INFINITY : INFINITY,
              [&] { return std::string("no single enumerated policy is optimal in every state"); });
}

// Lemma 3 from both sides. From below: random stochastic stationary and finite-memory
// policies, single-entry perturbations of AP-PI's policy and of a locally best stationary
// one. At the top: AP-PI's policy embedded with memory 2L (it must equal Q* at every node),
// and policy iteration over deterministic policies with memory 2L (it must reach Q* and no
// more). Every value is the reference chain's. Each candidate must stay below Q* (the
// reference) and below AP-PI's V + bound; AP-PI's V must reach each candidate's value within
// what the tolerance asked for allows (not its own bound), so a slightly suboptimal
// "optimum" fails against the samples at the top.
void lemma3(const Model& m, std::mt19937_64& rng, const Context& ctx, Tally& tally) {
  const ref::Digits d(m);
  const ref::Optimum opt = ref::augmented_optimum(m, d);
  const std::uint32_t L = m.period(), S = m.num_states(), A = m.num_actions();
  const double tol = 1e-10, g = m.discount;
  const apsolve::SolveResult r = solve_pi(ctx, m, options(tol));
  tally.check(solver_finished(r), solver_finished(r) ? -INFINITY : INFINITY,
              [&] { return fmt::format("AP-PI stopped with '{}'", apsolve::to_string(r.outcome.status)); });
  // AP-PI's tables are within e = 2 tol of its policy's values and its policy is greedy within
  // e, so the policy loses at most 3e / (1 - gamma) and its reported V at most e more.
  const double e = 2 * tol, policy_loss = 3 * e / (1 - g), value_loss = policy_loss + e;
  // Every value a candidate reaches at phase 0 bounds AP-PI's V(s) from below (within
  // value_loss) and, by Lemma 3, from above (within its bound).
  auto against_ap_pi = [&](const std::string& name, const ref::ChainValues& c) {
    for (std::uint32_t s = 0; s < S; ++s) {
      const double v = c.at(0, s, 0), ap = r.values[s];
      const double above = r.outcome.error_bound + c.error + slack(v), below = value_loss + c.error + slack(v);
      tally.check(v <= ap + above, (v - ap) / above, [&] {
        return fmt::format("{}: V({}) = {:.17g} above AP-PI's {:.17g} (bound {:.3g})", name, s, v, ap, r.outcome.error_bound);
      });
      tally.check(ap >= v - below, (v - ap) / below, [&] {
        return fmt::format("{}: V({}) = {:.17g} beats AP-PI's {:.17g} by more than tolerance {:.3g} allows ({:.3g})",
                           name, s, v, ap, tol, below);
      });
    }
  };
  // V^pi(t, s, prev) <= Q*_{t mod L}(s, prev) at every node of the chain; with `exact`, also
  // >= Q* - exact (a candidate at the top).
  auto against_optimum = [&](const std::string& name, const ref::ChainValues& c, std::optional<double> exact) {
    for (std::uint32_t t = 0; t < c.period; ++t)
      for (std::uint32_t s = 0; s < S; ++s)
        for (std::uint32_t prev = 0; prev < (t % L == 0 ? 1u : A); ++prev) {
          const double v = c.at(t, s, prev), vs = opt.at(t % L, s, prev);
          const double allowed = opt.bound + c.error + slack(vs);
          tally.check(v <= vs + allowed, (v - vs) / allowed, [&] {
            return fmt::format("{}: V(t={}, s={}, prev={}) = {:.17g}, optimum {:.17g} (allowed {:.3g})", name, t, s,
                               prev, v, vs, allowed);
          });
          if (!exact) continue;
          const double below = *exact + allowed;
          tally.check(v >= vs - below, (vs - v) / below, [&] {
            return fmt::format("{}: V(t={}, s={}, prev={}) = {:.17g} below the optimum {:.17g} (allowed {:.3g})", name,
                               t, s, prev, v, vs, below);
          });
        }
  };
  auto evaluate = [&](const std::string& name, std::uint32_t period, const ref::Rule& rule,
                      std::optional<double> exact = std::nullopt) -> std::optional<ref::ChainValues> {
    auto chain = ref::chain_values(m, d, period, rule);
    if (!chain) {
      tally.count("policies skipped (chain too large)");
      return chain;
    }
    tally.count("policies evaluated on the chain");
    against_optimum(name, *chain, exact);
    against_ap_pi(name, *chain);
    return chain;
  };

  // From below: stochastic policies outside Pi_L.
  for (int i = 0; i < 2; ++i)
    evaluate("stationary stochastic factorized", L, factorized_rule(d, random_factor_probs(m, d, rng)));
  const std::uint32_t M = 2 * L;  // memory beyond Pi_L
  auto table = std::make_shared<std::vector<ref::Executed>>(std::uint64_t{M} * S * A);
  for (auto& ex : *table) {
    const std::uint64_t k = 1 + apsolve::uniform_below(rng, 3);
    for (std::uint64_t j = 0; j < k; ++j)
      ex.push_back({static_cast<std::uint32_t>(apsolve::uniform_below(rng, A)), uniform(rng, 0.05, 1.0)});
    double total = 0.0;
    for (const auto& pr : ex) total += pr.second;
    for (auto& pr : ex) pr.second /= total;
  }
  evaluate(fmt::format("stochastic finite-memory (period {})", M), M,
           [&d, table, S, A](std::uint32_t t, std::uint32_t s, std::uint32_t prev, ref::Executed& out) {
             out.clear();
             for (const auto& [proposed, p] : (*table)[(std::uint64_t{t} * S + s) * A + prev])
               out.push_back({d.project(t, prev, proposed), p});
           });
  const ref::Rule greedy = ref::deterministic_rule(r.policy, d);
  evaluate("AP-PI's policy with 10% random proposals", L,
           [&d, greedy](std::uint32_t t, std::uint32_t s, std::uint32_t prev, ref::Executed& out) {
             greedy(t, s, prev, out);
             out[0].second = 0.9;
             for (std::uint32_t q = 0; q < d.A; ++q) out.push_back({d.project(t, prev, q), 0.1 / d.A});
           });

  // At the top: AP-PI's policy, embedded with memory 2L, is optimal at every node.
  const ref::FiniteMemoryPolicy embedded = ref::embed(r.policy, d, S, M);
  evaluate(fmt::format("AP-PI's policy with memory {}", M), M, ref::finite_memory_rule(embedded, d), policy_loss);
  // Just below it: one entry (t, s, x) of AP-PI's policy changed to another free part.
  for (int i = 0; i < 3; ++i) {
    const auto t = static_cast<std::uint32_t>(apsolve::uniform_below(rng, L));
    if (d.free_count(t) < 2) continue;
    PeriodicPolicy p = r.policy;
    auto& a = p.actions[t][apsolve::uniform_below(rng, p.actions[t].size())];
    const std::uint32_t x = d.fixed_index(t, a), f = d.free_index(t, a);
    const auto f2 = static_cast<std::uint32_t>((f + 1 + apsolve::uniform_below(rng, d.free_count(t) - 1)) % d.free_count(t));
    a = d.compose(t, x, f2);
    evaluate(fmt::format("AP-PI's policy with entry {} of phase {} changed", &a - p.actions[t].data(), t), L,
             ref::deterministic_rule(p, d));
  }
  // A locally best stationary policy under persistence: from AP-PI's phase-0 actions (every
  // factor is free at phase 0), keep each single-state change that raises sum_s V(0, s). Each
  // change tried is a single-entry perturbation of the incumbent and is checked as well.
  std::vector<std::uint32_t> stationary(S);
  for (std::uint32_t s = 0; s < S; ++s) stationary[s] = r.policy.actions[0][s];
  auto total = [&](const ref::ChainValues& c) {
    double j = 0.0;
    for (std::uint32_t s = 0; s < S; ++s) j += c.at(0, s, 0);
    return j;
  };
  PeriodicPolicy incumbent = ref::stationary_policy(m, d, stationary);
  if (auto best = evaluate("stationary policy of AP-PI's phase-0 actions", L, ref::deterministic_rule(incumbent, d))) {
    for (int i = 0; i < 8 && A > 1; ++i) {
      std::vector<std::uint32_t> next = stationary;
      const auto s = static_cast<std::uint32_t>(apsolve::uniform_below(rng, S));
      next[s] = static_cast<std::uint32_t>((next[s] + 1 + apsolve::uniform_below(rng, A - 1)) % A);
      const PeriodicPolicy p = ref::stationary_policy(m, d, next);
      const auto c = evaluate("locally best stationary policy with one state changed", L, ref::deterministic_rule(p, d));
      if (c && total(*c) > total(*best)) stationary = next, best = c;
    }
  }
  // Policy iteration over memory-2L policies from a random one: below Q* all the way, and at
  // its fixed point equal to Q* (memory does not help), so AP-PI's V must reach it.
  ref::FiniteMemoryPolicy start;
  start.period = M, start.S = S, start.A = A;
  start.proposal.resize(std::uint64_t{M} * S * A);
  for (auto& q : start.proposal) q = static_cast<std::uint32_t>(apsolve::uniform_below(rng, A));
  const auto it = ref::finite_memory_iteration(m, d, std::move(start));
  if (!it) {
    tally.count("finite-memory policy iterations skipped (chain too large)");
    return;
  }
  tally.count("finite-memory policy iterations", 1);
  tally.count("finite-memory policy iteration steps", it->iterations);
  double scale = 0.0;
  for (double x : it->values.v) scale = std::max(scale, std::abs(x));
  // At a fixed point no node gains more than `tie`, so it is within tie / (1 - gamma) of Q*.
  const double tie = 2.0 * it->values.error + 1e-12 * (1.0 + scale);
  const std::string name = fmt::format("policy iteration with memory {} ({} steps)", M, it->iterations);
  tally.check(it->stable, it->stable ? -INFINITY : INFINITY,
              [&] { return fmt::format("{}: not stable after its cap", name); });
  against_optimum(name, it->values, it->stable ? std::optional<double>(tie / (1 - g)) : std::nullopt);
  against_ap_pi(name, it->values);
}

bool same_model(const Model& a, const Model& b) {
  if (a.discount != b.discount || a.num_states() != b.num_states() || a.factors.size() != b.factors.size())
    return false;
  for (std::size_t k = 0; k < a.factors.size(); ++k)
    if (a.factors[k].values.size() != b.factors[k].values.size() ||
        a.factors[k].persistence != b.factors[k].persistence)
      return false;
  const auto &p = a.transitions, &q = b.transitions;
  return p.group_start() == q.group_start() && p.row_start() == q.row_start() && p.column() == q.column() &&
         p.value() == q.value() && a.reward == b.reward && a.initial == b.initial;
}

void figure1(const Model& m, std::mt19937_64& rng, const Context& ctx, Tally& tally) {
  if (ctx.figure1) {
    const bool same = same_model(*ctx.figure1, apsolve::make_figure1());
    tally.check(same, same ? -INFINITY : INFINITY, [] { return std::string("models/figure1.json differs from make_figure1()"); });
  }
  const ref::Digits d(m);
  const std::uint32_t S = m.num_states(), A = m.num_actions();
  const apsolve::SolveResult r = solve_pi(ctx, m, options(1e-10));
  const double analytic = std::pow(m.discount, 6) / (1 - m.discount);
  const double ok = r.outcome.error_bound + slack(analytic);
  tally.check(std::abs(r.objective - analytic) <= ok, std::abs(r.objective - analytic) / ok, [&] {
    return fmt::format("AP-PI's objective {:.17g} is not gamma^6/(1-gamma) = {:.17g}", r.objective, analytic);
  });
  const double optimum_floor = r.objective - r.outcome.error_bound;  // what the non-stationary optimum surely reaches
  tally.record_max("AP-PI objective", r.objective);
  // margin = (value + its bound) / (optimum - its bound); strict claim: violated at >= 1.
  auto strictly_below = [&](double upper, const std::string& what) {
    tally.check(upper < optimum_floor, upper / optimum_floor, [&] {
      return fmt::format("{} reaches at most {:.17g}, AP-PI at least {:.17g}", what, upper, optimum_floor);
    });
  };
  // Every stationary deterministic policy (|A|^|S| = 256), by the library and by the chain.
  std::uint64_t total = 1;
  for (std::uint32_t s = 0; s < S; ++s) total *= A;
  for (std::uint64_t code = 0; code < total; ++code) {
    std::vector<std::uint32_t> pi(S);
    for (std::uint32_t s = 0, c = static_cast<std::uint32_t>(code); s < S; ++s, c /= A) pi[s] = c % A;
    const auto ev = library_value(m, apsolve::stationary_policy(m.schedule, pi));
    strictly_below(ev.objective + ev.outcome.error_bound, fmt::format("stationary policy #{} (evaluate_policy)", code));
    const auto chain = ref::chain_values(m, d, d.L, [&](std::uint32_t t, std::uint32_t s, std::uint32_t prev,
                                                        ref::Executed& out) {
      out.assign(1, {d.project(t, prev, pi[s]), 1.0});
    });
    const double v = chain_objective(m, *chain);
    strictly_below(v + chain->error, fmt::format("stationary policy #{} (chain)", code));
    tally.record_max("best stationary deterministic objective", v);
  }
  tally.count("stationary deterministic policies", double(total));
  // Stationary stochastic factorized policies: probs[s][k] = (1 - p, p) for binary factors.
  // A grid of 5 values for the four parameters of s0 and s1 (s2 plays (0,1), the only way
  // on; s3 is absorbing), then 2000 uniform samples of all eight parameters.
  auto run = [&](const std::vector<double>& p, const std::string& what) {
    std::vector<std::vector<std::vector<double>>> probs(S);
    for (std::uint32_t s = 0; s < S; ++s)
      for (std::size_t k = 0; k < d.n.size(); ++k) probs[s].push_back({1 - p[s * 2 + k], p[s * 2 + k]});
    const auto chain = ref::chain_values(m, d, d.L, factorized_rule(d, std::move(probs)));
    const double v = chain_objective(m, *chain);
    strictly_below(v + chain->error, what);
    tally.record_max("best stochastic factorized objective", v);
  };
  const double grid[] = {0.0, 0.25, 0.5, 0.75, 1.0};
  for (double a : grid)
    for (double b : grid)
      for (double c : grid)
        for (double e : grid) {
          const std::vector<double> p{a, b, c, e, 0.0, 1.0, 0.5, 0.5};
          run(p, fmt::format("stochastic policy p(s0)=({},{}) p(s1)=({},{})", a, b, c, e));
        }
  for (int i = 0; i < 2000; ++i) {
    std::vector<double> p(2 * S);
    for (double& x : p) x = uniform(rng, 0.0, 1.0);
    run(p, fmt::format("random stochastic policy #{}", i));
  }
  tally.count("stochastic factorized policies", 625 + 2000);
}

void certified_bound(const Model& m, std::mt19937_64& rng, const Context& ctx, Tally& tally) {
  const ref::Digits d(m);
  const ref::Optimum opt = ref::augmented_optimum(m, d);
  const std::uint32_t S = m.num_states();
  std::vector<double> vstar(S);
  for (std::uint32_t s = 0; s < S; ++s) vstar[s] = opt.at(0, s, 0);
  const double jstar = objective_of(m, vstar);
  auto check_solve = [&](const std::string& name, const apsolve::SolveResult& r, double tolerance) {
    for (std::uint32_t s = 0; s <= S; ++s) {  // s == S: the objective
      const double v = s < S ? r.values[s] : r.objective, ref_v = s < S ? vstar[s] : jstar;
      const double allowed = r.outcome.error_bound + opt.bound0 + slack(ref_v);
      tally.check(std::abs(v - ref_v) <= allowed, std::abs(v - ref_v) / allowed, [&] {
        return fmt::format("{}: {} = {:.17g}, reference {:.17g}, |error| {:.3g}, bound {:.3g}", name,
                           s < S ? fmt::format("V({})", s) : std::string("objective"), v, ref_v,
                           std::abs(v - ref_v), r.outcome.error_bound);
      });
    }
    if (r.outcome.converged())  // "converged" promises that the bound meets the tolerance
      tally.check(r.outcome.error_bound <= tolerance, r.outcome.error_bound / tolerance, [&] {
        return fmt::format("{}: converged with bound {:.3g} above the tolerance {:.3g}", name, r.outcome.error_bound, tolerance);
      });
  };
  for (Evaluation e : {Evaluation::sweeps, Evaluation::direct, Evaluation::krylov})
    for (double tol : {1e-8, 1e-4})
      check_solve(fmt::format("ap-pi/{} tol {}", apsolve::to_string(e), tol), solve_pi(ctx, m, options(tol, e)), tol);
  for (double tol : {1e-8, 1e-4})
    check_solve(fmt::format("ap-vi tol {}", tol), apsolve::solve_ap_vi(*ctx.operators(m), options(tol, Evaluation::automatic)), tol);
  // Near the rounding floor the first certificate of a stable policy usually misses the
  // tolerance, so a solver that calls a looser bound "converged" shows here.
  check_solve("ap-pi/sweeps tol 1e-12", solve_pi(ctx, m, options(1e-12)), 1e-12);
  // A cap ends the solve early; the reported bound must still hold.
  auto capped = options(1e-8);
  capped.limits.max_iterations = 1;
  check_solve("ap-pi capped at 1 iteration", solve_pi(ctx, m, capped), 1e-8);
  capped.limits.max_iterations = 3;
  capped.evaluation = Evaluation::automatic;  // AP-VI has no evaluation to choose
  check_solve("ap-vi capped at 3 iterations", apsolve::solve_ap_vi(*ctx.operators(m), capped), 1e-8);

  // With R == 1 every value is 1/(1 - gamma), and from zero tables each solver's error equals
  // its bound exactly (the errors are uniform), so a bound too small by any factor shows here.
  if (m.discount > 0) {
    apsolve::Model flat = m;
    std::fill(flat.reward.begin(), flat.reward.end(), 1.0);
    const double exact = 1.0 / (1.0 - m.discount);
    auto check_flat = [&](const std::string& name, const apsolve::SolveResult& r) {
      const double allowed = r.outcome.error_bound + slack(exact);
      double err = 0.0;
      for (double v : r.values) err = std::max(err, std::abs(v - exact));
      tally.check(err <= allowed, err / allowed, [&] {
        return fmt::format("{} on R = 1: max |V - 1/(1-gamma)| = {:.3g} > bound {:.3g}", name, err, r.outcome.error_bound);
      });
    };
    auto few_cycles = options(1e-8, Evaluation::automatic);
    few_cycles.limits.max_iterations = 2;
    check_flat("ap-vi capped at 2 iterations", apsolve::solve_ap_vi(*ctx.operators(flat), few_cycles));
    check_flat("ap-pi tol 1e-6", solve_pi(ctx, flat, options(1e-6)));
  }

  // evaluate_policy's bound against the exact value of a random policy.
  const PeriodicPolicy pi = ref::random_policy(m, d, rng);
  const auto chain = ref::chain_values(m, d, d.L, ref::deterministic_rule(pi, d));
  if (!chain) {
    tally.count("policy evaluations skipped (chain too large)");
    return;
  }
  auto check_eval = [&](const std::string& name, const apsolve::EvaluationResult& ev) {
    for (std::uint32_t s = 0; s < S; ++s) {
      const double v = chain->at(0, s, 0), allowed = ev.outcome.error_bound + chain->error + slack(v);
      tally.check(std::abs(ev.values[s] - v) <= allowed, std::abs(ev.values[s] - v) / allowed, [&] {
        return fmt::format("{}: V({}) = {:.17g}, exact {:.17g}, bound {:.3g}", name, s, ev.values[s], v, ev.outcome.error_bound);
      });
    }
  };
  for (Evaluation e : {Evaluation::sweeps, Evaluation::direct, Evaluation::krylov})
    for (double tol : {1e-9, 1e-5})
      check_eval(fmt::format("evaluate_policy/{} tol {}", apsolve::to_string(e), tol),
                 apsolve::evaluate_policy(*ctx.operators(m), pi, apsolve::evaluation_options(options(tol, e))));
  auto few = options(1e-9);
  few.limits.max_sweeps = 2;
  check_eval("evaluate_policy capped at 2 sweeps", apsolve::evaluate_policy(*ctx.operators(m), pi, apsolve::evaluation_options(few)));
}

// Section 3's naive approach: open-loop macro-actions over one period, by the reference
// (ref::open_loop_optimum), which the library's solve_exhaustive must match. An open-loop plan is one
// history-dependent policy, so by Lemma 3 it never beats Q*; with deterministic transitions
// nothing is lost by planning open-loop, so it ties; on the shipped stochastic trap it loses.
void open_loop(const Model& m, std::mt19937_64&, const Context& ctx, Tally& tally) {
  const ref::Digits d(m);
  const auto ol = ref::open_loop_optimum(m, d, static_cast<std::uint64_t>(kEnumerationCap));
  if (!ol) {
    tally.count("models skipped (> 5000 macro-actions)");
    return;
  }
  // The library's exhaustive baseline (its Schedule, kernel and standard PI) against the
  // reference's enumeration, two-sided; then the reference against AP-PI.
  const std::uint64_t count = apsolve::macro_action_count(m);
  tally.check(count == ol->macro_actions, count == ol->macro_actions ? -INFINITY : INFINITY, [&] {
    return fmt::format("macro_action_count = {}, the reference enumerates {}", count, ol->macro_actions);
  });
  apsolve::BaselineOptions bo;
  bo.limits.tolerance = 1e-10;
  const apsolve::BaselineResult ex = apsolve::solve_exhaustive(m, bo);
  const apsolve::SolveResult r = solve_pi(ctx, m, options(1e-10));
  bool deterministic = true;
  for (double p : m.transitions.value()) deterministic = deterministic && p == 1.0;
  tally.count(deterministic ? "deterministic models" : "stochastic models");
  const std::uint32_t S = m.num_states();
  for (std::uint32_t s = 0; s <= S; ++s) {  // s == S: the objective
    const std::string where = s < S ? fmt::format("V({})", s) : std::string("objective");
    const double lib = s < S ? ex.values[s] : ex.objective, open = s < S ? ol->values[s] : ol->objective;
    const double same = ex.outcome.error_bound + ol->bound + slack(open);
    tally.check(std::abs(lib - open) <= same, std::abs(lib - open) / same, [&] {
      return fmt::format("solve_exhaustive's {} = {:.17g}, the reference open-loop optimum {:.17g} (bounds {:.3g}, {:.3g})",
                         where, lib, open, ex.outcome.error_bound, ol->bound);
    });
    const double closed = s < S ? r.values[s] : r.objective;
    const double allowed = ol->bound + r.outcome.error_bound + slack(closed);
    tally.check(open <= closed + allowed, (open - closed) / allowed, [&] {
      return fmt::format("open-loop {} = {:.17g} above AP-PI's {:.17g} (bounds {:.3g}, {:.3g})", where, open, closed,
                         ol->bound, r.outcome.error_bound);
    });
    if (deterministic)
      tally.check(std::abs(open - closed) <= allowed, std::abs(open - closed) / allowed, [&] {
        return fmt::format("deterministic model: open-loop {} = {:.17g}, AP-PI {:.17g}", where, open, closed);
      });
  }
  if (m.name == "open-loop-trap") {
    const double gap_floor = (r.objective - r.outcome.error_bound) - (ol->objective + ol->bound);
    tally.check(gap_floor > 0, gap_floor > 0 ? 0.0 : INFINITY, [&] {
      return fmt::format("open-loop-trap: open-loop {:.17g} is not strictly below AP-PI's {:.17g}", ol->objective, r.objective);
    });
    tally.record_max("open-loop-trap: AP-PI objective", r.objective);
    tally.record_max("open-loop-trap: open-loop objective", ol->objective);
  }
}

}  // namespace

std::vector<Property> optimality_properties() {
  return {
      {"Theorem 3 / Corollary 2",
       "AP-PI reaches the augmented-MDP optimum; on tiny models the best of all pi in Pi_L equals it",
       Scope::family, theorem3},
      {"Lemma 3",
       "no stochastic or finite-memory policy beats Q*; those at the top (AP-PI's policy with memory 2L, "
       "policy iteration with memory 2L) reach it",
       Scope::family, lemma3},
      {"Section 3 (Figure 1)",
       "all 256 stationary deterministic and sampled stochastic policies are strictly below AP-PI",
       Scope::figure1, figure1},
      {"Section 3 (open loop)",
       "solve_exhaustive equals the reference's open-loop optimum, which never beats AP-PI, ties on "
       "deterministic models and loses on open-loop-trap",
       Scope::family, open_loop},
      {"Certified bound", "|V - V_ref| <= reported error_bound for every solver, evaluation and cap",
       Scope::family, certified_bound},
  };
}

}  // namespace proofs
