// The stopping rule of property solves (docs/algorithms.md, "Stopping rule of property
// solves"): absolute or relative (Storm's --relative), precision_limit where the rule lies below
// what a double-precision certificate reaches, the a-priori enclosure where the expected steps
// exceed what doubles resolve, policy iteration's margin at values of 1e12, and its UMFPACK run
// where BiCGSTAB breaks down. The models are proofs-check's counterexamples (seed 1, zero-probs
// twist): shrunk ones by hand, whole ones in tests/precision/.
#include <cmath>
#include <limits>
#include <vector>

#include <doctest/doctest.h>

#include "apsolve/format.hpp"
#include "apsolve/request.hpp"
#include "property_reference.hpp"
#include "property_support.hpp"

namespace {

using apsolve::Model;
using apsolve::Status;
using apsolve::ToleranceKind;
using namespace property_support;
constexpr double kInf = std::numeric_limits<double>::infinity();

apsolve::PropertyOptions rule(double tol, ToleranceKind kind) {
  apsolve::PropertyOptions o = options(tol);
  o.limits.tolerance_kind = kind;
  o.limits.max_iterations = 2'000'000;
  return o;
}

// State 0 is the goal; state 1: action 0 loops (reward 0.6), action 1 reaches the goal with
// 1e-12, else loops (reward r). Rmin from 1 is r / (1 - p_loop): 3.1e10 at r = 0.0312.
Model exit_case(double r) {
  Model m = hand_model(
      2, 2,
      [](std::uint32_t s, std::uint32_t a) -> support::Row {
        if (s == 0) return {{a == 0 ? 1u : 0u, 1.0}};
        if (a == 0) return {{1, 1.0}};
        return {{0, 1e-12}, {1, 0.999999999999}};
      },
      [r](std::uint32_t s, std::uint32_t a) { return s == 1 ? (a == 1 ? r : 0.6) : 0.5; });
  m.labels = {{"goal", {0}}};
  return m;
}

// A model of tests/precision/, its "goal" label as a state mask, the reference's Rmax [F goal]
// and apsolve's, to a relative 1e-9 (proofs-check's rule).
struct PrecisionCase {
  Model m;
  std::vector<char> goal;
  std::vector<double> reference;
  PropertyResult r;
};
PrecisionCase rmax_case(const std::string& name) {
  PrecisionCase c;
  c.m = apsolve::load_model(std::string(APSOLVE_SOURCE_DIR) + "/tests/precision/" + name);
  c.goal.assign(c.m.num_states(), 0);
  for (const apsolve::Label& l : c.m.labels)
    if (l.name == "goal")
      for (std::uint32_t s : l.states) c.goal[s] = 1;
  c.reference = ref::reach_reward(c.m, c.goal, true).values;
  c.r = apsolve::check_property(c.m, "Rmax=? [ F \"goal\" ]", rule(1e-9, ToleranceKind::relative));
  return c;
}

}  // namespace

TEST_CASE("property precision: an absolute 1e-9 on a 3e10 value behind a 1e-12 exit ends precision_limit") {
  const double r = 0.031218185179556546;
  const Model m = exit_case(r);
  const double stored = r / (1.0 - 0.999999999999), normalised = r / 1e-12;  // 3.12154e10, 3.12182e10
  const double reference = ref::reach_reward(m, {1, 0}, false).values[1];
  CHECK(reference == doctest::Approx(normalised).epsilon(1e-12));
  for (ToleranceKind kind : {ToleranceKind::absolute, ToleranceKind::relative}) {
    CAPTURE(apsolve::to_string(kind));
    const PropertyResult a = apsolve::check_property(m, "Rmin=? [ F \"goal\" ]", rule(1e-9, kind));
    // Before: 2,000,000 sweeps to the cap. Now: policy iteration's certificate, then the floor.
    CHECK(a.outcome.status == Status::precision_limit);
    CHECK(a.outcome.sweeps < 10);
    CHECK(a.tolerance == 1e-9);
    CHECK(a.tolerance_kind == kind);
    const double lo = a.lower_values[1], hi = a.upper_values[1];
    CHECK(lo <= stored);
    CHECK(stored <= hi);
    CHECK(lo <= reference);
    CHECK(reference <= hi);
    // About 2e-3 relative: 9 times the rounding floor u (2 x) 1e12 = 4.4e-4 of the value.
    CHECK(hi - lo > 1e-4 * stored);
    CHECK(hi - lo < 1e-2 * stored);
  }
  // What doubles allow, asked relatively, is met.
  const PropertyResult met = apsolve::check_property(m, "Rmin=? [ F \"goal\" ]", rule(1e-2, ToleranceKind::relative));
  CHECK(met.outcome.converged());
  CHECK(met.upper_values[1] - met.lower_values[1] <= 1e-2 * met.lower_values[1]);
  CHECK(met.lower_values[1] <= reference);
  CHECK(reference <= met.upper_values[1]);
  // The same 1e-2 asked absolutely is below the floor (4.4e-4 * 3e10 = 1.4e7).
  CHECK(apsolve::check_property(m, "Rmin=? [ F \"goal\" ]", rule(1e-2, ToleranceKind::absolute)).outcome.status ==
        Status::precision_limit);
}

TEST_CASE("property precision: the relative rule is Storm's, per state") {
  using apsolve::allowed_width;
  CHECK(allowed_width(ToleranceKind::relative, 1e-6, 2.0, 3.0) == 2e-6);
  CHECK(allowed_width(ToleranceKind::relative, 1e-6, -3.0, -2.0) == 2e-6);
  CHECK(allowed_width(ToleranceKind::relative, 1e-6, -1.0, 1.0) == 0.0);
  CHECK(allowed_width(ToleranceKind::relative, 1e-6, 0.0, 0.0) == 0.0);
  CHECK(allowed_width(ToleranceKind::absolute, 1e-6, 1e12, 2e12) == 1e-6);
  // Probabilities of 1/2 and 1e-3: a relative 1e-6 asks 5e-7 and 1e-9 of them.
  const Model m = exit_case(1.0);
  const PropertyResult p = apsolve::check_property(m, "Pmax=? [ F \"goal\" ]", rule(1e-6, ToleranceKind::relative));
  CHECK(p.outcome.converged());
  CHECK(p.lower_values[1] == 1.0);  // 1e-12 held for ever reaches it surely (graph)
}

TEST_CASE("property precision: two 1e-12 exits in a row are beyond doubles: 0 to inf, not a 1e74 certificate") {
  // proofs-check's shrunk Rmin case (seed 1, 200 models, random #146 zero-probs): goal 3; 0 pays
  // 1 to reach 1; 1 pays 1 and reaches 2 with 1e-12, else returns to 0; 2 pays 1 and reaches
  // the goal with 1e-12, else returns to 0 (the other actions: free moves back). Some 1e24
  // expected steps, beyond 1 / u: the old certificate passed its sweep with [0.75, -1.8e74].
  const Model m = hand_model(
      4, 2,
      [](std::uint32_t s, std::uint32_t a) -> support::Row {
        if (s == 0) return {{a == 0 ? 0u : 1u, 1.0}};
        if (s == 1) return a == 0 ? support::Row{{0, 0.999999999999}, {2, 1e-12}} : support::Row{{0, 1.0}};
        if (s == 2) return a == 0 ? support::Row{{0, 0.999999999999}, {3, 1e-12}} : support::Row{{1, 1.0}};
        return {{0, 1.0}};
      },
      [](std::uint32_t s, std::uint32_t a) { return s == 3 ? (a == 1 ? 1.0 : 0.0) : (a == 0 ? (s == 0 ? 0.0 : 1.0) : (s == 0 ? 1.0 : 0.0)); });
  Model labelled = m;
  labelled.labels = {{"goal", {3}}};
  const double reference = ref::reach_reward(labelled, {0, 0, 0, 1}, false).values[0];
  CHECK(std::isfinite(reference));
  CHECK(reference > 1e23);
  const PropertyResult r =
      apsolve::check_property(labelled, "Rmin=? [ F \"goal\" ]", rule(1e-9, ToleranceKind::relative));
  CHECK(r.outcome.status == Status::precision_limit);
  for (std::uint32_t s = 0; s < 3; ++s) {
    CAPTURE(s);
    CHECK(r.lower_values[s] == 0.0);
    CHECK(r.upper_values[s] == kInf);
  }
  CHECK(r.lower_values[3] == 0.0);
  CHECK(r.upper_values[3] == 0.0);
}

namespace {
// A 1e12 value behind 1e-12 exits (states 1 and 2): certified in a few policy steps, finite,
// around the reference and within 1 % of it.
void check_long_stay(const PropertyResult& r, const std::vector<double>& reference) {
  CHECK(r.outcome.sweeps < 20);
  CHECK((r.outcome.status == Status::converged || r.outcome.status == Status::precision_limit));
  for (std::uint32_t s = 1; s < 3; ++s) {
    CAPTURE(s);
    CHECK(std::isfinite(r.upper_values[s]));
    CHECK(r.lower_values[s] <= reference[s]);
    CHECK(reference[s] <= r.upper_values[s]);
    CHECK(r.upper_values[s] - r.lower_values[s] < 1e-2 * reference[s]);
  }
}
}  // namespace

TEST_CASE("property precision: Rmax of 6.7e11 whose actions differ by a reward of 1 is certified") {
  // proofs-check's shrunk Rmax case (random #146 zero-probs, c = 3): goal 0; from 1 and 2 the
  // actions 1 and 2 pay 1 and leave with 1e-12, action 0 pays 0 and goes to the goal. Policy
  // iteration's 1e-12 margin (1.0 at these values) kept a policy whose certificate failed, and
  // value iteration could not bound it: [2e6, inf) after 2,000,000 sweeps.
  Model m = hand_model(
      3, 3,
      [](std::uint32_t s, std::uint32_t a) -> support::Row {
        if (s == 0) return {{a == 0 ? 0u : 1u, 1.0}};
        if (s == 1) return a == 0 ? support::Row{{0, 1.0}} : support::Row{{0, 1e-12}, {1, 0.999999999999}};
        if (a == 0) return {{0, 1.0}};
        return a == 1 ? support::Row{{0, 1e-12}, {1, 0.999999999999}} : support::Row{{1, 1.0}};
      },
      [](std::uint32_t s, std::uint32_t a) { return s == 0 ? (a == 1 ? 0.0 : 1.0) : (a == 0 ? 0.0 : 1.0); });
  m.factors[0].persistence = 3;
  m.rebuild_schedule();
  m.labels = {{"goal", {0}}};
  const std::vector<double> reference = ref::reach_reward(m, {1, 0, 0}, true).values;
  CHECK(reference[1] == doctest::Approx(1e12).epsilon(1e-3));
  const PropertyResult r = apsolve::check_property(m, "Rmax=? [ F \"goal\" ]", rule(1e-9, ToleranceKind::relative));
  check_long_stay(r, reference);
}

TEST_CASE("property precision: a gain of 0.5 on values of 1e12 is taken after the tight solve (the 1e-15 margin)") {
  // Goal 0; from 1, action 0 pays 1 and leaves with 1e-12 (the proper policy the attractor
  // starts from: action 1 does not leave), action 1 pays 0.5 and moves to 2, which pays 1 and
  // leaves with 1e-12, else returns to 1. Rmax from 1 is 1.5e12 (action 1), 1e12 under action 0:
  // the improvement's gain 0.5 + V(2) - V(1) = 0.5 lies below the loose solves' margin 1e-12 of
  // the value (1.0) and above the tight one's (1e-3). Kept with the loose margin, the certificate
  // fails (G(hi) exceeds hi at 1 by 0.5) and value iteration cannot bound 1e12 behind 1e-12 exits.
  Model m = hand_model(
      3, 2,
      [](std::uint32_t s, std::uint32_t a) -> support::Row {
        if (s == 0) return {{0, 1.0}};
        if (s == 1 && a == 1) return {{2, 1.0}};
        return {{0, 1e-12}, {1, 0.999999999999}};
      },
      [](std::uint32_t s, std::uint32_t a) { return s == 0 ? 0.0 : (s == 1 && a == 1 ? 0.5 : 1.0); });
  m.labels = {{"goal", {0}}};
  const std::vector<double> reference = ref::reach_reward(m, {1, 0, 0}, true).values;
  CHECK(reference[1] == doctest::Approx(1.5e12).epsilon(1e-3));
  const PropertyResult r = apsolve::check_property(m, "Rmax=? [ F \"goal\" ]", rule(1e-9, ToleranceKind::relative));
  CHECK(r.policy.actions[0][1] == 1);
  check_long_stay(r, reference);
}

TEST_CASE("property precision: --relative is a property rule, and the solution says which rule and whether met") {
  apsolve::Request q;
  q.limits.tolerance_kind = ToleranceKind::relative;
  CHECK_THROWS_AS(apsolve::admit_request(q), apsolve::RequestError);
  q.property = "Rmin=? [ F \"goal\" ]";
  q.limits.tolerance = 1e-2;
  const apsolve::Answer a = apsolve::solve(exit_case(0.031218185179556546), q);
  CHECK(a.solution.extra["stopping_rule"]["kind"] == "relative");
  CHECK(a.solution.extra["stopping_rule"]["tolerance"] == 1e-2);
  CHECK(a.solution.extra["stopping_rule"]["met"] == true);
  CHECK(a.solution.extra["status"] == "converged");
  q.limits.tolerance_kind = ToleranceKind::absolute;
  const apsolve::Answer b = apsolve::solve(exit_case(0.031218185179556546), q);
  CHECK(b.solution.extra["stopping_rule"]["met"] == false);
  CHECK(b.solution.extra["status"] == "tolerance below certifiable precision");
}

TEST_CASE("property precision: where BiCGSTAB breaks down, policy iteration's UMFPACK run certifies Rmax of 1.1e12") {
  // Before: BiCGSTAB's values reached 1e148 on the second policy, no certificate, and value
  // iteration stopped at its cap (2,000,000 sweeps) with [7e5, inf) against 2.3e11.
  const PrecisionCase c = rmax_case("random-146-rmax-1e12.json");
  const Model& m = c.m;
  const std::vector<double>& reference = c.reference;
  const PropertyResult& r = c.r;
  CHECK(reference[4] == doctest::Approx(1.1485842390915798e12).epsilon(1e-12));
  // Certified, wider than a relative 1e-9: about the rounding floor u (2 x) 1e12 of 1e12 values
  // behind 1e-12 exits, 4e9 where the values are 1e12 and 2e11 alike (a state of 1.2: 0.0065).
  CHECK(r.outcome.status == Status::precision_limit);
  CHECK(r.outcome.sweeps < 20);
  for (std::uint32_t s = 0; s < m.num_states(); ++s) {
    CAPTURE(s);
    CHECK(r.lower_values[s] <= reference[s] * (1.0 + 1e-12));
    CHECK(reference[s] * (1.0 - 1e-12) <= r.upper_values[s]);
    CHECK(r.upper_values[s] - r.lower_values[s] <= 5e-3 * reference[4]);
  }
  CHECK(r.upper_values[7] - r.lower_values[7] < 1e-2);
  CHECK(r.upper_values[4] - r.lower_values[4] > 1e-9 * reference[4]);
  // Rmin on the same model needs no exit of 1e-12 and converges.
  const PropertyResult mn = apsolve::check_property(m, "Rmin=? [ F \"goal\" ]", rule(1e-9, ToleranceKind::relative));
  CHECK(mn.outcome.converged());
  const std::vector<double> least = ref::reach_reward(m, c.goal, false).values;
  for (std::uint32_t s = 0; s < m.num_states(); ++s) {
    CAPTURE(s);
    CHECK(mn.lower_values[s] <= least[s] + 1e-12);
    CHECK(least[s] <= mn.upper_values[s] + 1e-12);
  }
}

TEST_CASE("property precision: Rmax of 3e23 and 4e23: the UMFPACK run cycles or finds I - P singular: 0 to inf") {
  // Before: 2,000,000 sweeps to the cap. Now: the direct run's answers lose every digit (values
  // beyond 2^48 times the largest reward while its improvement cycles; a singular factorisation),
  // so the a-priori enclosure with precision_limit, in a few policy steps.
  for (const char* name : {"random-454-rmax-3e23.json", "random-971-rmax-4e23.json"}) {
    CAPTURE(name);
    const PrecisionCase c = rmax_case(name);
    const std::vector<char>& goal = c.goal;
    const std::vector<double>& reference = c.reference;
    const PropertyResult& r = c.r;
    CHECK(r.outcome.status == Status::precision_limit);
    CHECK(r.outcome.sweeps == 0);
    std::uint32_t huge = 0;
    for (std::uint32_t s = 0; s < c.m.num_states(); ++s) {
      CAPTURE(s);
      if (goal[s]) {
        CHECK(r.lower_values[s] == 0.0);
        CHECK(r.upper_values[s] == 0.0);
        continue;
      }
      huge += reference[s] > 1e23;
      CHECK(r.lower_values[s] == 0.0);
      CHECK(r.upper_values[s] == kInf);
    }
    CHECK(huge >= 3);
  }
}

TEST_CASE("property precision: Rmax of 5.5e11 below its rounding floor ends precision_limit, not at the sweep cap") {
  // The floor's loose solve had an entry of -2.6e-14 beside 2.5e8; a negative entry made the
  // floor unknown, and interval iteration swept the certified enclosure to its cap.
  const PrecisionCase c = rmax_case("random-2676-rmax-6e11.json");
  const std::vector<double>& reference = c.reference;
  const PropertyResult& r = c.r;
  CHECK(reference[0] == doctest::Approx(553982936051.10376).epsilon(1e-12));
  CHECK(r.outcome.status == Status::precision_limit);
  CHECK(r.outcome.sweeps < 20);
  for (std::uint32_t s = 0; s < 2; ++s) {
    CAPTURE(s);
    CHECK(r.lower_values[s] <= reference[s]);
    CHECK(reference[s] <= r.upper_values[s]);
    CHECK(r.upper_values[s] - r.lower_values[s] > 1e-9 * reference[s]);   // the rule is below the floor
    CHECK(r.upper_values[s] - r.lower_values[s] < 1e-2 * reference[s]);   // about 3e-3
  }
}

TEST_CASE("property precision: Pmax of 1e-12 whose best action gains 1e-24 is certified, not swept to the cap") {
  // proofs-check's #4909 (seed 1, 5000 models), shrunk. Under persistence 2, state 5 at phase 0
  // may exit to 0 (action 1) or hold action 0 through a 1e-12 loop with state 2 that reaches the
  // goal at rate 1e-12 (value 5e-13); at the exit's values that action gains 1e-24, under policy
  // iteration's improvement margin of 1e-15, so the certificate's sweep failed and interval
  // iteration, 1e-12 per sweep, stopped at the cap with [1e-20, 1] (10^4 sweeps, proofs-check's).
  Model m = apsolve::load_model(std::string(APSOLVE_SOURCE_DIR) + "/tests/precision/random-4909-pmax-1e-12.json");
  std::vector<char> goal(m.num_states(), 0), safe(m.num_states(), 0);
  for (const apsolve::Label& l : m.labels)
    for (std::uint32_t s : l.states) (l.name == "goal" ? goal : safe)[s] = 1;
  const std::vector<double> reference = ref::reach_probability(m, safe, goal, true).values;
  CHECK(reference[5] == doctest::Approx(5e-13).epsilon(1e-9));
  CHECK(reference[4] == doctest::Approx(1.5e-12).epsilon(1e-9));
  apsolve::PropertyOptions o = rule(1e-9, ToleranceKind::absolute);
  o.limits.max_iterations = 10'000;
  const PropertyResult r = apsolve::check_property(m, "Pmax=? [ \"safe\" U \"goal\" ]", o);
  CHECK(r.outcome.status == Status::converged);
  CHECK(r.outcome.sweeps < 20);
  // The returned policy achieves the optimum: its exact value on the augmented chain lies inside.
  const std::vector<double> achieved = ref::policy_reach_probability(m, r.policy, safe, goal);
  for (std::uint32_t s = 0; s < m.num_states(); ++s) {
    CAPTURE(s);
    CHECK(r.lower_values[s] <= reference[s] * (1.0 + 1e-12));
    CHECK(reference[s] * (1.0 - 1e-12) <= r.upper_values[s]);
    CHECK(r.upper_values[s] - r.lower_values[s] <= 1e-9);
    CHECK(r.lower_values[s] <= achieved[s] * (1.0 + 1e-12));
    CHECK(achieved[s] == doctest::Approx(reference[s]).epsilon(1e-6));
  }
}

TEST_CASE("property precision: Pmin whose Krylov enclosure is wide gets the direct run's, not the cap") {
  // proofs-check's #190 (seed 3, 5000 models), shrunk: Pmin [F goal] of 5e-13 at state 4 behind
  // 1e-12 loops (states 4 and 6, persistence 2). BiCGSTAB's answer certifies, but its residual
  // (1.3e-13 on condition 1e12) times the expected steps (1.5e11) gave [0, 0.019], while the rounding
  // floor is 3.7e-10: the rule 1e-9 is certifiable, and interval iteration (1e-12 per sweep) ran
  // to the cap. The direct run's residual is rounding: its enclosure meets the rule.
  Model m = apsolve::load_model(std::string(APSOLVE_SOURCE_DIR) + "/tests/precision/random-s3-190-pmin-1e-12.json");
  std::vector<char> goal(m.num_states(), 0), all(m.num_states(), 1);
  for (const apsolve::Label& l : m.labels)
    if (l.name == "goal")
      for (std::uint32_t s : l.states) goal[s] = 1;
  const std::vector<double> reference = ref::reach_probability(m, all, goal, false).values;
  CHECK(reference[4] == doctest::Approx(5e-13).epsilon(1e-4));
  apsolve::PropertyOptions o = rule(1e-9, ToleranceKind::absolute);
  o.limits.max_iterations = 10'000;
  const PropertyResult r = apsolve::check_property(m, "Pmin=? [ F \"goal\" ]", o);
  CHECK(r.outcome.status == Status::converged);
  CHECK(r.outcome.sweeps < 100);
  for (std::uint32_t s = 0; s < m.num_states(); ++s) {
    CAPTURE(s);
    CHECK(r.upper_values[s] - r.lower_values[s] <= 1e-9);
    // The reference reads rows normalised, apsolve as stored: they differ by the rows' defect
    // (2.2e-17) times the expected steps (1e12): 5.00011e-13 against 5e-13 at state 4.
    CHECK(r.lower_values[s] <= reference[s] * (1.0 + 1e-4));
    CHECK(reference[s] * (1.0 - 1e-4) <= r.upper_values[s]);
  }
}
