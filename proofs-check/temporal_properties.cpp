// Properties of the PRISM/Storm properties under persistence (include/apsolve/properties.hpp),
// on the random family with labels drawn at random: the certified bounds contain the
// independent reference (tests/reference/property_reference.*), Pmin <= Pmax, the step-bounded
// values rise in k below the unbounded one, coarser persistence never helps the maximiser, and
// (1 - gamma) V_gamma tends to the long-run average on unichain models.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "apsolve/properties.hpp"
#include "apsolve/solvers.hpp"
#include "properties.hpp"
#include "property_reference.hpp"

namespace proofs {

using apsolve::Model;
using apsolve::PropertyResult;

namespace {

constexpr double kTolerance = 1e-9;
// The reference solves dense systems over (t, s, prev): models past this many nodes are skipped.
constexpr std::uint64_t kReferenceNodes = 1500;

// What doubles allow: probabilities lie in [0, 1], where an absolute 1e-9 is millions of ulps;
// R[F] values reach 1e12 (behind 1e-12 exits), whose ulp is 1e-4, so their width is asked
// relative to the value (Storm's --relative). Bounded ones are exact either way.
apsolve::ToleranceKind rule_of(const std::string& text) {
  const apsolve::Property p = apsolve::parse_property(text);
  return p.measure == apsolve::Measure::reward && p.path == apsolve::PathOperator::eventually
             ? apsolve::ToleranceKind::relative
             : apsolve::ToleranceKind::absolute;
}

// The sweep cap of every solve here. Where a correct solve converges on this family it needs
// few sweeps (at most 90 on 5000 models, seed 1: policy iteration certifies the unbounded
// properties, its sweeps are its policy steps); the others stop at any cap (a long-run average's
// slow components). 10^4 leaves a hundred times that, and keeps a faulty sweep that never
// converges (the source mutant properties-sweep-min-as-max) from spinning: at 2 * 10^6 sweeps a
// solve (and as many steps for each attempt at the rewards' upper bound), proofs-check --models
// 12 ran past the mutation script's 300 s; at 10^4 it fails in 8 s. The largest count of a
// converged solve is recorded (maxima), so a solver that comes near the cap shows.
constexpr std::uint64_t kSweepCap = 10'000;

PropertyResult check(const Model& m, const std::string& text, Tally& tally) {
  apsolve::PropertyOptions o;
  o.limits.tolerance = kTolerance;
  o.limits.tolerance_kind = rule_of(text);
  o.limits.max_iterations = kSweepCap;
  PropertyResult r = apsolve::check_property(m, text, o);
  if (r.outcome.converged()) tally.record_max("sweeps of a converged solve", static_cast<double>(r.outcome.sweeps));
  return r;
}

// An independent bound of the width a double-precision certificate can reach on R[F] (what
// apsolve's precision_limit claims, docs/algorithms.md): one rounding u per row of magnitude
// at most 2 X + r_max (X the largest finite reference value), accumulated over the expected
// steps to the goal, at most X / r_min under an optimal policy (each step earns r_min or more);
// 64 covers the certificate's factors (2 d w, d = 2 residual + 4.5 u size). Rmax with a reward
// 0: where it is finite every policy reaches the goal almost surely, so the certifying one's
// steps are at most the largest maximal expected steps (ref::pmin_steps over all states: from a
// node with Pmin (F goal) = 1 no node with Pmin = 0 is reachable). Rmin with a reward 0: an
// optimal policy may stay in zero-reward end components, so the steps are the returned policy's
// (as for Pmax below: ref::policy_reward_steps until goal or an infinite node, at least its
// certificate's), and one that may never arrive certifies nothing (0: a precision_limit there
// is a violation). Pmin and Pmax have their own (below).
double floor_of(double magnitude, double steps) {
  const double u = std::ldexp(1.0, -52);
  if (64.0 * u * steps >= 1.0) return INFINITY;  // the rounding reaches the value: nothing certifiable
  return 64.0 * u * magnitude * steps;
}
double certifiable_width(const Model& m, const std::vector<char>& goal, const std::vector<double>& reference,
                         bool reward, bool maximise, const apsolve::PeriodicPolicy& policy) {
  if (!reward) return 0.0;
  double X = 0.0, rmin = INFINITY, rmax = 0.0;
  for (double x : reference)
    if (std::isfinite(x)) X = std::max(X, x);
  for (std::uint32_t s = 0; s < m.num_states(); ++s)
    for (std::uint32_t a = 0; a < m.num_actions() && !goal[s]; ++a) {
      const double r = m.reward[m.row(s, a)];
      rmin = std::min(rmin, r), rmax = std::max(rmax, r);
    }
  const double steps = rmin > 0.0  ? X / rmin
                       : maximise  ? ref::pmin_steps(m, std::vector<char>(m.num_states(), 1), goal)
                                   : ref::policy_reward_steps(m, policy, goal);
  return std::isinf(steps) ? 0.0 : floor_of(2.0 * X + rmax, std::max(1.0, steps));
}
// Pmin [hold U goal], on the augmented MDP over (t, s, prev) as apsolve's product decides it:
// from a node with Pmin > 0 every policy leaves the undecided nodes almost surely (one that stays
// for ever in them has probability 0), so the reference's largest maximal expected steps until
// goal, a node outside hold or one with Pmin = 0 (ref::pmin_steps) bounds the certifying
// policy's, and apsolve's undecided nodes are among these; rows of magnitude at most 3 (values
// and constants in [0, 1]). Pmin = 0 is per node: a state whose phase-0 Pmin is 0 can be
// undecided at phase t > 0 under a held action (random #3369, seed 1: 1e12 steps, counted 1 by state).
double certifiable_pmin_width(const Model& m, const std::vector<char>& hold, const std::vector<char>& goal) {
  return floor_of(3.0, std::max(1.0, ref::pmin_steps(m, hold, goal)));
}
// Pmax [hold U goal]: where an optimal policy may stay for ever (end components) no bound on the
// steps of all policies exists, so the floor is the returned policy's: apsolve's certificate
// bounds the rounding by its certifying policy's expected steps to a fixed node (Pmax 0 or 1,
// goal, outside hold) in the collapsed system, and the returned policy is that one with each
// collapsed end component walked to its exit, which takes at least as many steps
// (ref::policy_steps on the augmented MDP). A policy that may stay for ever among the others
// certifies nothing and is not optimal there (its value is below Pmax > 0): floor 0, so that a
// precision_limit with it is a violation. Random #4909 (seed 1, shrunk): a 2-state loop with
// 1e-12 exits, 1e12 steps, [0.4996, 0.5004] at a floor of 0.04.
double certifiable_pmax_width(const Model& m, const apsolve::PeriodicPolicy& policy, const std::vector<char>& hold,
                              const std::vector<char>& goal) {
  const double steps = ref::policy_steps(m, policy, hold, goal);
  return std::isinf(steps) ? 0.0 : floor_of(3.0, std::max(1.0, steps));
}

// The model with rewards |R| (R[F] needs them non-negative) and labels "goal" (non-empty) and
// "safe" drawn at random, or the model's own where it has them (a written counterexample,
// which carries the drawn ones: the draws are made either way, so the later ones replay);
// the masks per state come back too.
struct Labelled {
  Model m;
  std::vector<char> goal, safe, all;
};
Labelled labelled(const Model& base, std::mt19937_64& rng) {
  Labelled l{base, {}, {}, {}};
  const std::uint32_t S = base.num_states();
  for (double& r : l.m.reward) r = std::abs(r);
  l.goal.assign(S, 0), l.safe.assign(S, 0), l.all.assign(S, 1);
  for (std::uint32_t s = 0; s < S; ++s) {
    if (uniform(rng, 0, 1) < 0.3) l.goal[s] = 1;
    if (uniform(rng, 0, 1) < 0.6) l.safe[s] = 1;
  }
  if (std::find(l.goal.begin(), l.goal.end(), 1) == l.goal.end()) l.goal[rng() % S] = 1;
  std::vector<apsolve::Label> labels;
  for (auto [name, mask] : {std::pair{"goal", &l.goal}, std::pair{"safe", &l.safe}}) {
    const auto own = std::find_if(base.labels.begin(), base.labels.end(), [&](const auto& x) { return x.name == name; });
    apsolve::Label label{name, {}};
    if (own != base.labels.end()) {
      label = *own;
      mask->assign(S, 0);
      for (std::uint32_t s : label.states) (*mask)[s] = 1;
    } else {
      for (std::uint32_t s = 0; s < S; ++s)
        if ((*mask)[s]) label.states.push_back(s);
    }
    labels.push_back(std::move(label));
  }
  l.m.labels = std::move(labels);
  return l;
}

bool reference_fits(const Model& m, Tally& tally) {
  const std::uint64_t nodes = std::uint64_t{m.period()} * m.num_states() * m.num_actions();
  if (nodes <= kReferenceNodes) return true;
  tally.count("models skipped (augmented MDP too large for the dense reference)");
  return false;
}

// Every state's reference value lies in the enclosure, whose width meets the stopping rule
// asked for (converged), or, where apsolve says the rule is below what doubles certify
// (precision_limit), is within the independent `floor` (certifiable_width) while the rule
// asked for less than it somewhere.
void contains(const std::string& what, const PropertyResult& r, const std::vector<double>& reference, double floor,
              Tally& tally) {
  const bool at_floor = r.outcome.status == apsolve::Status::precision_limit;
  bool below = false;  // some state's rule asks for less than the floor
  for (std::size_t s = 0; s < reference.size(); ++s)
    below = below || (std::isfinite(reference[s]) &&
                      apsolve::allowed_width(r.tolerance_kind, r.tolerance, r.lower_values[s], r.upper_values[s]) < floor);
  const bool finished = r.outcome.converged() || (at_floor && below);
  tally.check(finished, finished ? -INFINITY : INFINITY, [&] {
    return fmt::format("{}: stopped with '{}'{}", what, apsolve::to_string(r.outcome.status),
                       at_floor ? fmt::format(" where every state's rule is above the certifiable width {:.3g}", floor) : "");
  });
  for (std::size_t s = 0; s < reference.size(); ++s) {
    const double lo = r.lower_values[s], hi = r.upper_values[s], x = reference[s];
    if (std::isinf(x) || std::isinf(lo)) {
      const bool same = std::isinf(x) == std::isinf(lo);
      tally.check(same, same ? -INFINITY : INFINITY, [&] {
        return fmt::format("{}: state {} has reference {} but bounds [{}, {}]", what, s, x, lo, hi);
      });
      continue;
    }
    if (std::isinf(hi)) {  // no upper bound (precision_limit): the lower one must hold
      tally.check(at_floor && lo <= x + slack(x), at_floor && lo <= x + slack(x) ? -INFINITY : INFINITY, [&] {
        return fmt::format("{}: state {}: reference {:.17g}, bounds [{:.17g}, inf] ('{}')", what, s, x, lo,
                           apsolve::to_string(r.outcome.status));
      });
      continue;
    }
    // Inside [lo, hi] up to rounding (the reference's eliminations are good to a few ulps).
    const double allowed = 0.5 * (hi - lo) + 1e-9 * (1.0 + std::abs(x));
    const double err = std::abs(x - 0.5 * (lo + hi));
    const double wide = at_floor ? std::max(floor, apsolve::allowed_width(r.tolerance_kind, r.tolerance, lo, hi))
                                 : apsolve::allowed_width(r.tolerance_kind, r.tolerance, lo, hi);
    tally.check(err <= allowed && hi - lo <= wide + slack(x), err / allowed, [&] {
      return fmt::format("{}: state {}: reference {:.17g}, bounds [{:.17g}, {:.17g}] ({} rule {:g}{})", what, s, x,
                         lo, hi, apsolve::to_string(r.tolerance_kind), r.tolerance,
                         at_floor ? fmt::format(", certifiable {:.3g}", floor) : "");
    });
  }
}

void reference_bounds(const Model& base, std::mt19937_64& rng, const Context&, Tally& tally) {
  if (!reference_fits(base, tally)) return;
  const Labelled l = labelled(base, rng);
  const auto k = static_cast<std::uint32_t>(rng() % 9);
  const std::string ks = std::to_string(k);
  for (bool mx : {true, false}) {
    const std::string d = mx ? "max" : "min";
    auto against = [&](const std::string& what, const std::string& text, const std::vector<double>& reference,
                       bool reward) {
      const PropertyResult r = check(l.m, text, tally);
      // The steps' bound may cost a reference solve: only where apsolve says precision_limit.
      const bool at_floor = r.outcome.status == apsolve::Status::precision_limit;
      contains(what, r, reference, at_floor ? certifiable_width(l.m, l.goal, reference, reward, mx, r.policy) : 0.0, tally);
    };
    auto probability = [&](const std::string& what, const std::string& text, const std::vector<char>& hold) {
      const std::vector<double> reference = ref::reach_probability(l.m, hold, l.goal, mx).values;
      const PropertyResult r = check(l.m, text, tally);
      // The steps' bound costs a reference solve: only where apsolve says precision_limit.
      const bool at_floor = r.outcome.status == apsolve::Status::precision_limit;
      const double floor = !at_floor ? 0.0
                           : mx      ? certifiable_pmax_width(l.m, r.policy, hold, l.goal)
                                     : certifiable_pmin_width(l.m, hold, l.goal);
      contains(what, r, reference, floor, tally);
    };
    probability("P" + d + " [F goal]", "P" + d + "=? [ F \"goal\" ]", l.all);
    probability("P" + d + " [safe U goal]", "P" + d + "=? [ \"safe\" U \"goal\" ]", l.safe);
    against("R" + d + " [F goal]", "R" + d + "=? [ F \"goal\" ]", ref::reach_reward(l.m, l.goal, mx).values, true);
    against("P" + d + " [safe U<=" + ks + " goal]", "P" + d + "=? [ \"safe\" U<=" + ks + " \"goal\" ]",
            ref::bounded(l.m, l.safe, l.goal, k, false, mx).values, false);
    against("R" + d + " [C<=" + ks + "]", "R" + d + "=? [ C<=" + ks + " ]",
            ref::bounded(l.m, l.all, l.goal, k, true, mx).values, false);
  }
  tally.count("models checked against the reference");
}

Model as_checked(const Model& base, std::mt19937_64& rng) { return labelled(base, rng).m; }

// Pmin <= Pmax per state; the step-bounded values never fall as k grows and stay below the
// unbounded enclosure's upper end (F<=k is a sub-event of F).
void bounded_rise(const Model& base, std::mt19937_64& rng, const Context&, Tally& tally) {
  const Labelled l = labelled(base, rng);
  const std::uint32_t S = l.m.num_states();
  const PropertyResult mx = check(l.m, "Pmax=? [ \"safe\" U \"goal\" ]", tally),
                       mn = check(l.m, "Pmin=? [ \"safe\" U \"goal\" ]", tally);
  for (std::uint32_t s = 0; s < S; ++s) {
    const double gap = mn.lower_values[s] - mx.upper_values[s];
    tally.check(gap <= slack(1.0), gap / slack(1.0), [&] {
      return fmt::format("state {}: Pmin >= {:.17g} > Pmax <= {:.17g}", s, mn.lower_values[s], mx.upper_values[s]);
    });
  }
  for (const PropertyResult* unbounded : {&mx, &mn}) {
    const std::string d = unbounded == &mx ? "max" : "min";
    std::vector<double> last(S, 0.0);
    for (std::uint32_t k = 0; k <= 48; k += 1 + static_cast<std::uint32_t>(rng() % 8)) {
      const PropertyResult b = check(l.m, "P" + d + "=? [ \"safe\" U<=" + std::to_string(k) + " \"goal\" ]", tally);
      for (std::uint32_t s = 0; s < S; ++s) {
        const double fall = last[s] - b.values[s], over = b.values[s] - unbounded->upper_values[s];
        tally.check(fall <= slack(1.0) && over <= slack(1.0), std::max(fall, over) / slack(1.0), [&] {
          return fmt::format("P{} [safe U<={} goal] at state {} is {:.17g}: the previous bound gave {:.17g}, the "
                             "unbounded value is at most {:.17g}", d, k, s, b.values[s], last[s],
                             unbounded->upper_values[s]);
        });
        last[s] = b.values[s];
      }
    }
    double gap = 0.0;
    for (std::uint32_t s = 0; s < S; ++s) gap = std::max(gap, unbounded->lower_values[s] - last[s]);
    tally.record_max("P" + d + ": largest gap below the unbounded value at the last k", gap);
  }
}

// Every c'_k a multiple of c_k: the coarse policies are fine ones, so the maximiser cannot gain
// and the minimiser cannot lose (Rmin [F]: cannot get cheaper).
void coarser_persistence(const Model& base, std::mt19937_64& rng, const Context&, Tally& tally) {
  const Labelled l = labelled(base, rng);
  Model coarse = l.m;
  for (auto& f : coarse.factors) f.persistence *= 1 + static_cast<std::uint32_t>(rng() % 2);
  coarse.factors[0].persistence *= coarse.factors[0].persistence == l.m.factors[0].persistence ? 2 : 1;
  coarse.rebuild_schedule();
  if (std::uint64_t{coarse.period()} * coarse.num_states() * coarse.num_actions() > 20000) {
    tally.count("models skipped (coarse product too large)");
    return;
  }
  const auto k = std::to_string(rng() % 10);
  for (const std::string& p : std::vector<std::string>{"Pmax=? [ F \"goal\" ]", "Pmax=? [ \"safe\" U<=" + k + " \"goal\" ]",
                                                      "Rmax=? [ C<=" + k + " ]", "Rmax=? [ LRA ]"}) {
    const PropertyResult c = check(coarse, p, tally), f = check(l.m, p, tally);
    const double gain = c.lower - f.upper, allowed = slack(f.upper);
    tally.check(gain <= allowed, gain / allowed, [&] {
      return fmt::format("{}: coarser persistence gives at least {:.17g}, the finer at most {:.17g}", p, c.lower, f.upper);
    });
  }
  for (const std::string p : {"Pmin=? [ \"safe\" U \"goal\" ]", "Rmin=? [ F \"goal\" ]"}) {
    const PropertyResult c = check(coarse, p, tally), f = check(l.m, p, tally);
    if (std::isinf(f.lower) || std::isinf(c.lower)) {
      const bool ok = !std::isinf(f.lower) || std::isinf(c.lower);
      tally.check(ok, ok ? -INFINITY : INFINITY, [&] { return p + ": infinite for the finer persistence only"; });
      continue;
    }
    const double gain = f.lower - c.upper, allowed = slack(f.lower);
    tally.check(gain <= allowed, gain / allowed, [&] {
      return fmt::format("{}: coarser persistence gives at most {:.17g}, the finer at least {:.17g}", p, c.upper, f.lower);
    });
  }
}

// On a unichain model, |(1 - gamma) V_gamma - g| <= (1 - gamma) span(h). The model is made
// unichain (indeed ergodic in the state) by mixing every row with the uniform distribution at
// weight w = 1/2; over one period the state chain contracts by (1 - w)^L at most, so
// span(h) <= 2 L span(R) / (1 - (1 - w)^L) <= 4 L span(R), the allowance used.
void lra_limit(const Model& base, std::mt19937_64&, const Context&, Tally& tally) {
  Model m = base;
  const std::uint32_t S = m.num_states(), A = m.num_actions();
  const auto& P = base.transitions;
  apsolve::TransitionBuilder b;
  for (std::uint32_t s = 0; s < S; ++s) {
    for (std::uint32_t a = 0; a < A; ++a) {
      std::vector<double> row(S, 0.5 / S);
      const std::uint64_t r = base.row(s, a);
      for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j) row[P.column()[j]] += 0.5 * P.value()[j];
      for (std::uint32_t t = 0; t < S; ++t) b.add_entry(t, row[t]);
      b.end_row();
    }
    b.end_state();
  }
  m.transitions = b.finish();
  double rmin = INFINITY, rmax = -INFINITY;
  for (double r : m.reward) rmin = std::min(rmin, r), rmax = std::max(rmax, r);
  for (bool mx : {true, false}) {
    const PropertyResult g = check(m, mx ? "Rmax=? [ LRA ]" : "Rmin=? [ LRA ]", tally);
    Model neg = m;  // Rmin: the maximiser of -R
    if (!mx)
      for (double& r : neg.reward) r = -r;
    for (double gamma : {0.99, 0.9999}) {
      neg.discount = gamma, neg.has_discount = true;
      apsolve::SolveOptions o;
      o.limits.tolerance = 1e-10;
      o.limits.threads = 1;
      o.limits.max_iterations = 500;  // a faulty kernel that never certifies ends here; AP-PI needs a few
      o.limits.max_sweeps = 200000;
      const apsolve::SolveResult v = apsolve::solve_ap_pi(neg, o);
      for (std::uint32_t s = 0; s < S; ++s) {
        const double limit = (mx ? 1.0 : -1.0) * (1 - gamma) * v.values[s];
        const double allowed = (1 - gamma) * (4.0 * m.period() * (rmax - rmin) + v.outcome.error_bound) +
                               0.5 * (g.upper_values[s] - g.lower_values[s]) + slack(limit);
        const double err = std::abs(limit - g.values[s]);
        tally.check(err <= allowed, err / allowed, [&] {
          return fmt::format("R{} [LRA] at state {} is {:.17g}, (1 - gamma) V_gamma at gamma = {} is {:.17g} "
                             "(allowed {:.3g})", mx ? "max" : "min", s, g.values[s], gamma, limit, allowed);
        });
      }
    }
  }
}

}  // namespace

std::vector<Property> temporal_properties() {
  return {
      {"Properties (reference)",
       "P/R max/min of F, U, U<=k, C<=k with random labels: the bounds contain the reference's values",
       Scope::family, reference_bounds, as_checked},
      {"Properties (bounded rise)", "Pmin <= Pmax; P[safe U<=k goal] rises in k, below the unbounded value",
       Scope::family, bounded_rise, as_checked},
      {"Properties (coarser c_k)",
       "c'_k multiples of c_k: Pmax, Rmax [C<=k], Rmax [LRA] no higher; Pmin, Rmin [F] no lower",
       Scope::family, coarser_persistence, as_checked},
      {"Properties (LRA limit)", "on unichain models (1 - gamma) V_gamma tends to R[LRA] as gamma -> 1",
       Scope::family, lra_limit},
  };
}

}  // namespace proofs
