// Properties on models with state-dependent choices (contract, rule "next": null): the AP
// route (check_property's product), the product route (the augmented baseline, --compare) and
// a property's simulation, against hand-derived values and the mask-aware property reference
// of tests/reference (its augmented MDP executes Digits::executed: the held digits where an
// available pair keeps them, else the proposal itself).
#include <cmath>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "apsolve/format.hpp"
#include "apsolve/simulation.hpp"
#include "apsolve/table_layout.hpp"
#include "property_reference.hpp"
#include "property_support.hpp"

using apsolve::Model;
using apsolve::PropertyResult;
using namespace property_support;

namespace {

// s0 -> s1 under either value of x (reward 1 for x=0); s1 offers only x=0 (to goal, reward 2;
// x=1 would lead to the trap). With c = 2, phase 1 in s1 holds s0's x: holding x=1 has no
// available completion, so the hold is released and x=0 is executed. Goal: reward 1 per step.
const char* kHeld = R"({
  "format": "fa-mdp/1", "name": "held", "states": ["s0", "s1", "goal", "trap"],
  "factors": [{"name": "x", "values": 2, "persistence": 2}],
  "labels": {"goal": ["goal"], "trap": ["trap"]},
  "initial": {"s0": 1.0},
  "transitions": [
    {"state": "s1", "action": [1], "next": null},
    {"state": "s0", "action": [0], "next": {"s1": 1}, "reward": 1},
    {"state": "s0", "action": [1], "next": {"s1": 1}},
    {"state": "s1", "action": [0], "next": {"goal": 1}, "reward": 2},
    {"state": "goal", "action": "*", "next": {"goal": 1}, "reward": 1},
    {"state": "*", "action": "*", "next": {"trap": 1}}
  ]})";

// Every executed rule of a result is a candidate of the persistence rule (TableLayout's check).
void check_executable(const Model& m, const PropertyResult& r) {
  const apsolve::TableLayout layout(m.schedule, m.num_states());
  CHECK_NOTHROW(layout.check(r.policy, true, &m));
  for (std::uint32_t i = 0; i < r.steps.steps(); ++i)
    CHECK_NOTHROW(layout.check_rule(i % m.period(), r.steps.actions[i], true, &m));
}

// How many (t, s, x) of the model release their hold (the case the tests must reach).
int releases(const Model& m) {
  int n = 0;
  for (std::uint32_t t = 0; t < m.period(); ++t)
    for (std::uint32_t s = 0; s < m.num_states(); ++s)
      for (std::uint32_t x = 0; x < m.schedule.fixed_count(t); ++x) n += apsolve::hold_released(m, t, s, x);
  return n;
}

RandomCase masked_case(std::uint64_t seed) {
  RandomCase rc = random_case(seed);
  rc.m = ref::with_random_mask(rc.m, 0.4, 1000 + seed);
  return rc;
}

}  // namespace

TEST_CASE("masked properties: a released hold, exact values on both routes") {
  const Model m = apsolve::model_from_json(nlohmann::json::parse(kHeld), "held.json");
  REQUIRE(m.has_mask());
  REQUIRE(apsolve::hold_released(m, 1, 1, 1));
  // Pmin would be 0 and Rmin 1 if the minimiser could take s1's unavailable x=1 (its empty row
  // counts 0): both are the released hold's x=0 instead.
  for (const auto& [p, value] : std::vector<std::pair<std::string, double>>{
           {"Pmin=? [ F \"goal\" ]", 1.0}, {"Pmax=? [ F \"trap\" ]", 0.0}, {"Pmax=? [ F<=1 \"goal\" ]", 0.0},
           {"Pmin=? [ F<=2 \"goal\" ]", 1.0}, {"Rmin=? [ F \"goal\" ]", 2.0}, {"Rmax=? [ F \"goal\" ]", 3.0},
           {"Rmin=? [ C<=3 ]", 3.0}, {"Rmax=? [ C<=3 ]", 4.0}, {"Rmin=? [ LRA ]", 1.0}}) {
    INFO(p);
    const PropertyResult r = check(m, p);
    CHECK(r.outcome.converged());
    CHECK(r.lower <= value + 1e-9);
    CHECK(r.upper >= value - 1e-9);
    check_executable(m, r);
    const auto rows = compare_routes(m, p, 1e-9);  // the augmented route: the same numbers
    CHECK(rows[1].lower <= value + 1e-9);
    CHECK(rows[1].upper >= value - 1e-9);
  }
  // The policy: phase 1 in s1 holding x=1 executes x=0 (stored under x=1: the release).
  const PropertyResult rmin = check(m, "Rmin=? [ F \"goal\" ]");
  CHECK(rmin.policy.actions[0][0] == 1);      // s0: x=1, reward 0
  CHECK(rmin.policy.actions[1][1 * 2 + 1] == 0);
  // The written ap-solution/1 keeps the released entry, and reads back against the mask.
  const nlohmann::json doc = apsolve::solution_to_json(apsolve::property_solution(m, rmin), m);
  CHECK(apsolve::solution_from_json(doc, "sol.json", m).policy.actions == rmin.policy.actions);
  // The front door answers it (it refused masked models before).
  CHECK(apsolve::solve(m, property_request("Pmin=? [ F \"goal\" ]", 1e-9)).solution.objective ==
        doctest::Approx(1.0));
}

TEST_CASE("masked properties: every property's enclosure holds the reference on both routes") {
  int checked = 0, released = 0;
  for (std::uint64_t seed = 1; seed <= 9; ++seed) {
    const auto [m, goal, safe, all] = masked_case(seed);
    INFO("seed ", seed);
    REQUIRE(m.has_mask());
    released += releases(m);
    const double tol = 1e-8;
    apsolve::BaselineOptions o;
    o.limits.tolerance = tol;
    for (bool mx : {true, false}) {
      const std::string dir = mx ? "max" : "min";
      struct Case {
        std::string text;
        std::vector<double> reference;
        double tol;
      };
      const std::vector<Case> cases{
          {"P" + dir + "=? [ F \"goal\" ]", ref::reach_probability(m, all, goal, mx).values, tol},
          {"P" + dir + "=? [ \"safe\" U \"goal\" ]", ref::reach_probability(m, safe, goal, mx).values, tol},
          {"R" + dir + "=? [ F \"goal\" ]", ref::reach_reward(m, goal, mx).values, tol},
          {"P" + dir + "=? [ \"safe\" U<=7 \"goal\" ]", ref::bounded(m, safe, goal, 7, false, mx).values, 1e-12},
          {"R" + dir + "=? [ C<=6 ]", ref::bounded(m, all, goal, 6, true, mx).values, 1e-12}};
      for (const Case& c : cases) {
        INFO(c.text);
        const PropertyResult ap = check(m, c.text, tol);
        check_contains(ap, c.reference, c.tol);
        check_executable(m, ap);
        const auto aug = apsolve::solve_augmented_property(m, apsolve::parse_property(c.text), o);
        check_contains(aug.result, c.reference, c.tol);
        check_executable(m, aug.result);
        compare_routes(m, c.text, tol);
      }
      // The returned policy attains the value, executed by the reference's own rule.
      const PropertyResult until = check(m, "P" + dir + "=? [ \"safe\" U \"goal\" ]", tol);
      const std::vector<double> attained = ref::policy_reach_probability(m, until.policy, safe, goal);
      for (std::uint32_t s = 0; s < m.num_states(); ++s) {
        CHECK(attained[s] >= until.lower_values[s] - 1e-7);
        CHECK(attained[s] <= until.upper_values[s] + 1e-7);
      }
      compare_routes(m, "R" + dir + "=? [ LRA ]", tol);  // multichain gains: the routes agree
      ++checked;
    }
  }
  CHECK(checked == 18);
  CHECK(released >= 20);  // the release is exercised, not only the kept holds
}

TEST_CASE("masked properties: simulating the returned policy agrees with the exact value") {
  int agreed = 0, checked = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const Model m = masked_case(seed).m;
    for (const std::string& p : simulated_properties()) {
      INFO("seed ", seed, ": ", p);
      const PropertyResult r = check(m, p);
      // The stored form, as apsolve simulate reads it: the step rules pass the mask's check.
      // A seed per property: the draws (and so the misses) are independent across the cases.
      const apsolve::SimulationResult s = simulate_stored(m, r, 400, 1000 * seed + checked);
      CHECK(s.episodes == 4000);
      agreed += apsolve::property_simulation_verdict(s, r.lower, r.upper) == apsolve::SimulationVerdict::agrees;
      ++checked;
    }
  }
  CHECK(checked == 40);
  CHECK(agreed >= 38);  // 95 % intervals: two misses in 40 allowed
}

TEST_CASE("masked properties: a rule that takes an unavailable pair is refused") {
  const Model m = apsolve::model_from_json(nlohmann::json::parse(kHeld), "held.json");
  const PropertyResult r = check(m, "Pmax=? [ F<=2 \"goal\" ]");
  nlohmann::json doc = apsolve::step_policy_json(m, r.steps);
  doc["steps"][1]["actions"][1][1] = 1u;  // step 1, s1 holding x=1: x=1 is not available there
  CHECK_THROWS_WITH_AS(apsolve::step_policy_from_json(doc, m, "sol.json"),
                       doctest::Contains("/step_policy/steps/1/actions/1/1: joint action 1 is not available in state \"s1\""),
                       apsolve::InputError);
  apsolve::StepPolicy steps = r.steps;
  steps.actions[1][1 * 2 + 1] = 1;
  apsolve::SimulationOptions so;
  so.episodes = 10;
  CHECK_THROWS_WITH_AS(apsolve::simulate_property(m, r.property, r.policy, steps, so),
                       doctest::Contains("not available in state s1"), std::invalid_argument);
}
