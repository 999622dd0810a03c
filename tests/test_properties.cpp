// Properties under persistence (include/apsolve/properties.hpp): the syntax and its errors,
// labels and undiscounted models in the formats, hand-derived values (Figure 1, end
// components), the certified bounds against the independent reference (tests/reference,
// policy iteration on the full augmented MDP), and the relations between properties.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/properties.hpp"
#include "apsolve/request.hpp"
#include "apsolve/solvers.hpp"
#include "property_reference.hpp"
#include "reference.hpp"
#include "property_support.hpp"
#include "test_support.hpp"

namespace {

using apsolve::Model;
using apsolve::PropertyError;
using apsolve::PropertyResult;
using nlohmann::json;
constexpr double kInf = std::numeric_limits<double>::infinity();
using namespace property_support;

std::size_t error_column(const Model& m, const std::string& text) {
  try {
    apsolve::check_property(m, text);
  } catch (const PropertyError& e) {
    CHECK(e.file() == "property");
    CHECK(e.pointer() == "column " + std::to_string(e.column()));
    return e.column();
  }
  return 0;
}

}  // namespace

TEST_CASE("properties: the syntax of the contract parses into its parts") {
  using namespace apsolve;
  Property p = parse_property("Pmax=? [ F \"goal\" ]");
  CHECK(p.measure == Measure::probability);
  CHECK(p.direction == Direction::max);
  CHECK(p.path == PathOperator::eventually);
  CHECK(!p.bounded());
  CHECK(p.goal.kind == StateFormula::Kind::label);
  CHECK(p.goal.label == "goal");
  CHECK(p.hold.kind == StateFormula::Kind::constant);

  p = parse_property("Pmin=?[\"a\"&!\"b\" U<=12 (\"c\"|false)]");
  CHECK(p.direction == Direction::min);
  CHECK(p.path == PathOperator::until);
  CHECK(*p.step_bound == 12);
  CHECK(p.hold.kind == StateFormula::Kind::conjunction);
  CHECK(p.hold.operands[1].kind == StateFormula::Kind::negation);
  CHECK(p.goal.kind == StateFormula::Kind::disjunction);

  p = parse_property("  Rmin=? [ C<=7 ]  ");
  CHECK(p.measure == Measure::reward);
  CHECK(p.path == PathOperator::cumulative);
  CHECK(*p.step_bound == 7);
  CHECK(parse_property("R=? [ S ]").path == PathOperator::long_run);
  CHECK(parse_property("Rmax=? [LRA]").direction == Direction::max);
  CHECK(parse_property("P=? [ true U \"x\" | \"y\" & \"z\" ]").goal.kind == StateFormula::Kind::disjunction);
  // & binds tighter than | on either side: "a" & "b" | "c" is (a & b) | c.
  p = parse_property("P=? [ F \"a\" & \"b\" | \"c\" ]");
  CHECK(p.goal.kind == StateFormula::Kind::disjunction);
  REQUIRE(p.goal.operands.size() == 2);
  CHECK(p.goal.operands[0].kind == StateFormula::Kind::conjunction);
  CHECK(p.goal.operands[1].label == "c");
}

TEST_CASE("properties: a malformed property names its column") {
  const Model m = figure1();
  CHECK(error_column(m, "Qmax=? [ F \"goal\" ]") == 1);
  CHECK(error_column(m, "Pmax=? [ F \"goal\" ") == 19);  // the end: "]" missing
  CHECK(error_column(m, "Pmax=? [ F<=x \"goal\" ]") == 13);
  CHECK(error_column(m, "Pmax=? [ F<=-1 \"goal\" ]") == 13);
  CHECK(error_column(m, "Pmax=? [ F<=2.5 \"goal\" ]") == 13);
  CHECK(error_column(m, "Pmax=? [ \"goal\" ]") == 17);  // no U
  CHECK(error_column(m, "Pmax=? [ F \"goal\" & ]") == 21);
  CHECK(error_column(m, "Pmax=? [ F \"goal ]") == 12);
  CHECK(error_column(m, "Pmax=? [ F \"hazard\" ]") == 12);  // undefined label
  CHECK(error_column(m, "Pmax=? [ F \"goal\" ] x") == 21);
  CHECK(error_column(m, "P=? [ F \"goal\" ]") == 1);  // a model with choices
  CHECK(error_column(m, "Rmax=? [ C ]") == 12);
  try {
    apsolve::check_property(m, "Pmax=? [ F \"hazard\" ]");
  } catch (const PropertyError& e) {
    CHECK(std::string(e.what()).find("property: at column 12: the model defines no label \"hazard\"") == 0);
  }
}

TEST_CASE("properties: init and deadlock are predefined, model labels win") {
  Model m = figure1();
  CHECK(apsolve::satisfying_states(m, apsolve::parse_property("P=? [ F \"deadlock\" ]").goal) ==
        std::vector<char>{0, 0, 0, 1});  // s3 is absorbing
  CHECK(apsolve::satisfying_states(m, apsolve::parse_property("P=? [ F \"init\" ]").goal) ==
        std::vector<char>{1, 0, 0, 0});
  m.labels.push_back({"init", {2}});
  CHECK(apsolve::satisfying_states(m, apsolve::parse_property("P=? [ F !\"init\" & true ]").goal) ==
        std::vector<char>{1, 1, 0, 1});
}

TEST_CASE("properties: labels and a missing discount survive every encoding") {
  Model m = figure1();
  m.discount = 1.0, m.has_discount = false;
  const json doc = apsolve::model_to_json(m);
  CHECK(!doc.contains("discount"));
  CHECK(doc.at("labels") == json{{"goal", {"s3"}}, {"start", {"s0"}}});
  support::TempDir dir("properties");
  for (const char* name : {"m.json", "m.cbor", "m.msgpack", "m.fab"}) {
    apsolve::write_model(m, dir.path / name);
    const Model back = apsolve::load_model(dir.path / name);
    INFO(name);
    CHECK(ref::model_differences(m, back) == "");
  }
  json one = doc;
  one["discount"] = 1.0;
  const Model from_one = apsolve::model_from_json(one, "one.json");
  CHECK(!from_one.has_discount);
  one["discount"] = 0.5;
  CHECK(apsolve::model_from_json(one, "half.json").has_discount);
  // A discounted model with labels keeps both.
  Model d = figure1();
  apsolve::write_model(d, dir.path / "d.fab");
  CHECK(ref::model_differences(d, apsolve::load_model(dir.path / "d.fab")) == "");
}

TEST_CASE("properties: bad labels are refused with their JSON pointer") {
  const json base = apsolve::model_to_json(figure1());
  auto pointer_of = [&](const json& labels) {
    json doc = base;
    doc["labels"] = labels;
    try {
      apsolve::model_from_json(doc, "bad.json");
    } catch (const apsolve::InputError& e) {
      return e.pointer() + " | " + e.problem();
    }
    return std::string("accepted");
  };
  CHECK(pointer_of(json::array()).starts_with("/labels | "));
  CHECK(pointer_of(json{{"goal", "s3"}}).starts_with("/labels/goal | "));
  CHECK(pointer_of(json{{"9lives", {"s3"}}}).starts_with("/labels/9lives | a label name must match"));
  CHECK(pointer_of(json{{"goal", {"s3", "s9"}}}).starts_with("/labels/goal/1 | unknown state name"));
  CHECK(pointer_of(json{{"goal", {"s3", 4}}}).starts_with("/labels/goal/1 | "));
  CHECK(pointer_of(json{{"goal", {3, "s3", 1}}}) == "accepted");  // duplicates merge
  json doc = base;
  doc["labels"] = json{{"goal", {3, "s3", 1}}};
  CHECK(apsolve::model_from_json(doc, "ok.json").labels[0].states == std::vector<std::uint32_t>{1, 3});
}

TEST_CASE("properties: the discounted objective needs a discount") {
  Model m = figure1();
  CHECK_NOTHROW(apsolve::require_discount(m, "f.json"));
  m.has_discount = false, m.discount = 1.0;
  try {
    apsolve::require_discount(m, "f.json");
    FAIL("accepted");
  } catch (const apsolve::InputError& e) {
    CHECK(e.file() == "f.json");
    CHECK(e.pointer() == "/discount");
    CHECK(e.problem().find("a discount is needed") != std::string::npos);
  }
}

TEST_CASE("properties: Figure 1, the goal is reached surely, but not before step 6 under (2, 3)") {
  // By hand (docs/figure1.md): s3 needs (1,1) in s0, then (0,1) in s1 and s2; x changes only at
  // even steps, so s1 must be entered at an even step, s0 left at an odd one: first at t = 3
  // (y free), s3 at step 6. Without persistence s0 -> s1 -> s2 -> s3 takes 3 steps.
  for (std::uint32_t k = 0; k <= 9; ++k) {
    INFO("k = ", k);
    const PropertyResult r = check(figure1(), "Pmax=? [ F<=" + std::to_string(k) + " \"goal\" ]");
    CHECK(r.result == (k >= 6 ? 1.0 : 0.0));
    CHECK(r.lower == r.upper);
    CHECK(r.steps.steps() == k);
    CHECK(check(figure1(1, 1), "Pmax=? [ F<=" + std::to_string(k) + " \"goal\" ]").result == (k >= 3 ? 1.0 : 0.0));
    // Rewards 1 per step in s3 only: steps 6 .. k-1.
    CHECK(check(figure1(), "Rmax=? [ C<=" + std::to_string(k) + " ]").result == (k > 6 ? k - 6.0 : 0.0));
    CHECK(check(figure1(), "Rmin=? [ C<=" + std::to_string(k) + " ]").result == 0.0);  // stay in s0
  }
  // The step rules of F<=6 drive s0 to s3 in exactly 6 steps.
  const Model m = figure1();
  const PropertyResult r6 = check(m, "Pmax=? [ F<=6 \"goal\" ]");
  std::uint32_t s = 0, prev = 0;
  for (std::uint32_t i = 0; i < 6; ++i) {
    const std::uint32_t t = i % m.period();
    const std::uint32_t a = r6.steps.actions[i][s * m.schedule.fixed_count(t) + m.schedule.fixed_part(t, prev)];
    CHECK(m.schedule.fixed_part(t, a) == m.schedule.fixed_part(t, prev));  // persistence kept
    s = m.transitions.column()[m.transitions.row_start()[m.row(s, a)]];
    prev = a;
  }
  CHECK(s == 3);

  const PropertyResult pmax = check(m, "Pmax=? [ F \"goal\" ]");
  CHECK(pmax.lower == 1.0);
  CHECK(pmax.upper == 1.0);
  // Its policy reaches s3 from s0 surely, which no stationary policy does (docs/figure1.md).
  CHECK(ref::policy_reach_probability(m, pmax.policy, {1, 1, 1, 1}, {0, 0, 0, 1})[0] == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(check(m, "Pmin=? [ F \"goal\" ]").upper == 0.0);  // stay in s0
  CHECK(check(m, "Pmax=? [ !\"start\" U \"goal\" ]").result == 0.0);  // the start state is not allowed
  // Expected reward until the goal: 0 (every step before s3 has reward 0, and the policy that
  // reaches s3 exists), although s0, s1, s2 have zero-reward cycles; infinite for Rmax.
  const PropertyResult rmin = check(m, "Rmin=? [ F \"goal\" ]");
  CHECK(rmin.lower == 0.0);
  CHECK(rmin.upper == 0.0);  // decided on the graph, not iterated to a rounding term
  CHECK(ref::policy_reach_probability(m, rmin.policy, {1, 1, 1, 1}, {0, 0, 0, 1})[0] == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(std::isinf(check(m, "Rmax=? [ F \"goal\" ]").result));
  const PropertyResult lra = check(m, "Rmax=? [ LRA ]");
  CHECK(lra.lower <= 1.0);
  CHECK(lra.upper >= 1.0);
  CHECK(lra.upper - lra.lower <= 1e-9);
  CHECK(check(m, "Rmin=? [ S ]").upper <= 1e-9);
}

TEST_CASE("properties: end components where plain value iteration has the wrong fixed point") {
  // Pmax: states 0 <-> 1 form an end component (action 0 moves between them); action 1 in
  // state 0 reaches the goal 2 with 0.5 (else the trap 3), in state 1 with 0.25. Iteration
  // from 1 without collapsing the component stays at 1 there; the value is 0.5.
  const Model m = hand_model(4, 2, [](std::uint32_t s, std::uint32_t a) -> support::Row {
    if (s >= 2) return {{s, 1.0}};
    if (a == 0) return {{1 - s, 1.0}};
    return s == 0 ? support::Row{{2, 0.5}, {3, 0.5}} : support::Row{{2, 0.25}, {3, 0.75}};
  }, [](std::uint32_t s, std::uint32_t a) { return s == 0 && a == 1 ? 3.0 : s == 1 && a == 1 ? 1.0 : 0.0; });
  Model lm = m;
  lm.labels = {{"goal", {2}}, {"done", {2, 3}}};
  const PropertyResult p = check(lm, "Pmax=? [ F \"goal\" ]");
  CHECK(p.lower <= 0.5);
  CHECK(p.upper >= 0.5);
  CHECK(p.upper - p.lower <= 1e-9);
  CHECK(p.values[1] == doctest::Approx(0.5));
  CHECK(p.policy.actions[0][1] == 0);  // state 1 walks to state 0, which exits
  CHECK(p.policy.actions[0][0] == 1);
  // Rmin until done: the zero-reward cycle 0 <-> 1 has value 0 for value iteration from 0
  // (its least fixed point), but staying never reaches "done": the value is 1, leaving from 1.
  const PropertyResult r = check(lm, "Rmin=? [ F \"done\" ]");
  CHECK(r.lower <= 1.0);
  CHECK(r.upper >= 1.0);
  CHECK(r.upper - r.lower <= 1e-9);
  CHECK(r.policy.actions[0][0] == 0);  // to state 1 for free
  CHECK(r.policy.actions[0][1] == 1);
  CHECK(check(lm, "Rmax=? [ F \"done\" ]").result == kInf);  // a policy cycles forever
  const PropertyResult rmax_goal = check(lm, "Rmin=? [ F \"goal\" ]");
  CHECK(std::isinf(rmax_goal.result));  // the trap: no policy reaches the goal surely
}

TEST_CASE("properties: R[F] is exactly 0 where no reward is earned on the way") {
  // 0 -a0-> 1 -> goal 3 for free; 0 -a1-> 2, which earns 1 (a0) or 2 (a1) on its way to 3.
  // Rmin: 0 at states 0 and 1 (through 1), 1 at 2; Rmax: 2 at states 0 and 2, 0 at state 1
  // (nothing earning is reachable from it).
  Model m = hand_model(4, 2, [](std::uint32_t s, std::uint32_t a) -> support::Row {
    if (s == 0) return {{a == 0 ? 1u : 2u, 1.0}};
    return {{3, 1.0}};
  }, [](std::uint32_t s, std::uint32_t a) { return s == 2 ? 1.0 + a : 0.0; });
  m.labels = {{"goal", {3}}};
  const PropertyResult rmin = check(m, "Rmin=? [ F \"goal\" ]");
  CHECK(rmin.upper_values == std::vector<double>{0.0, 0.0, 1.0, 0.0});
  CHECK(rmin.lower_values == std::vector<double>{0.0, 0.0, 1.0, 0.0});
  CHECK(rmin.policy.actions[0][0] == 0);
  const PropertyResult rmax = check(m, "Rmax=? [ F \"goal\" ]");
  CHECK(rmax.lower_values[1] == 0.0);
  CHECK(rmax.upper_values[1] == 0.0);
  CHECK(rmax.values[0] == doctest::Approx(2.0));
  CHECK(rmax.policy.actions[0][0] == 1);
  for (bool mx : {true, false}) {
    const std::vector<double> x = ref::reach_reward(m, {0, 0, 0, 1}, mx).values;
    const PropertyResult& r = mx ? rmax : rmin;
    for (std::uint32_t s = 0; s < 4; ++s) {
      CHECK(r.lower_values[s] <= x[s]);
      CHECK(x[s] <= r.upper_values[s]);
    }
  }
}

TEST_CASE("properties: a long R[F] horizon, where the sound upper bound needs its geometric sum") {
  // State 0 earns 1 per step and leaves for the goal 1 with 0.001: R[F "goal"] = 1000. The
  // lower iterates settle within 1e-9 of 1000 from below; the upper bound from the first k
  // steps, x_k + y_k max x / (1 - max y), is 1000 only with the factor 1 / (1 - y) (y ~ 1/2
  // when it is taken): without it the enclosure ends below the value.
  Model m = hand_model(2, 1, [](std::uint32_t s, std::uint32_t) -> support::Row {
    return s == 0 ? support::Row{{0, 0.999}, {1, 0.001}} : support::Row{{1, 1.0}};
  }, [](std::uint32_t s, std::uint32_t) { return s == 0 ? 1.0 : 0.0; });
  m.labels = {{"goal", {1}}};
  for (const char* p : {"Rmin=? [ F \"goal\" ]", "Rmax=? [ F \"goal\" ]", "R=? [ F \"goal\" ]"}) {
    INFO(p);
    const PropertyResult r = check(m, p, 1e-6);
    CHECK(r.outcome.converged());
    CHECK(r.lower <= 1000.0);
    CHECK(r.upper >= 1000.0);
    CHECK(r.upper - r.lower <= 1e-6);
  }
}

TEST_CASE("properties: policy iteration on a long chain, whose proper policy needs the backward search") {
  // States 0 .. 29 in a line, goal 29: action 0 moves on with 1/2 for reward 1 (2 per state),
  // action 1 with 1/4 for 0.4 (1.6 per state). Each forward pass of the attractor reaches one
  // more state, so the first policy needs the backward search on the predecessor lists; policy
  // iteration still solves it in a few steps (value iteration would take thousands of sweeps).
  const std::uint32_t S = 30;
  Model m = hand_model(S, 2, [&](std::uint32_t s, std::uint32_t a) -> support::Row {
    if (s == S - 1) return support::Row{{s, 1.0}};
    return a == 0 ? support::Row{{s, 0.5}, {s + 1, 0.5}} : support::Row{{s, 0.75}, {s + 1, 0.25}};
  }, [](std::uint32_t, std::uint32_t a) { return a == 0 ? 1.0 : 0.4; });
  m.labels = {{"goal", {S - 1}}};
  for (const auto& [p, per_state] : {std::pair{"Rmin=? [ F \"goal\" ]", 1.6}, std::pair{"Rmax=? [ F \"goal\" ]", 2.0}}) {
    INFO(p);
    const PropertyResult r = check(m, p, 1e-6);
    const double exact = per_state * (S - 1);
    CHECK(r.outcome.converged());
    CHECK(r.lower <= exact + 1e-9);
    CHECK(r.upper >= exact - 1e-9);
    CHECK(r.upper - r.lower <= 1e-6);
    CHECK(r.outcome.sweeps < 50);
  }
}

TEST_CASE("properties: Pmax collapses the end components among the undecided states") {
  // States 0 <-> 1 are an end component (action 0) beside state 2, undecided too; action 1
  // reaches the goal 3 with 0.5 from 0, 0.25 from 1, 0.125 from 2 (else the trap 4), and
  // action 0 of state 2 joins the component. Pmax: 0.5 from 0, 1 and 2.
  Model m = hand_model(5, 2, [](std::uint32_t s, std::uint32_t a) -> support::Row {
    if (s >= 3) return {{s, 1.0}};
    if (a == 0) return {{s == 2 ? 0u : 1 - s, 1.0}};
    const double p = s == 0 ? 0.5 : s == 1 ? 0.25 : 0.125;
    return {{3, p}, {4, 1 - p}};
  }, [](std::uint32_t, std::uint32_t) { return 0.0; });
  m.labels = {{"goal", {3}}};
  const PropertyResult r = check(m, "Pmax=? [ F \"goal\" ]");
  CHECK(r.outcome.converged());
  for (std::uint32_t s = 0; s < 3; ++s) {
    INFO("state ", s);
    CHECK(r.lower_values[s] <= 0.5);
    CHECK(r.upper_values[s] >= 0.5);
    CHECK(r.upper_values[s] - r.lower_values[s] <= 1e-9);
  }
  CHECK(r.policy.actions[0][2] == 0);  // into the component, which exits from 0
  CHECK(r.policy.actions[0][0] == 1);
}

TEST_CASE("properties: long-run average on a multichain model") {
  // Two absorbing components: state 1 earns 2 per step, state 2 earns 1; from 0 action 0 goes
  // to 1 with 0.5 (else 2), action 1 to 2 surely; state 3 alternates with 4 (rewards 4, 0:
  // gain 2) or jumps to 2. Max gain from 0: 1.5, from 3: 2; min gain from 0: 1.
  const Model m = hand_model(5, 2, [](std::uint32_t s, std::uint32_t a) -> support::Row {
    switch (s) {
      case 0: return a == 0 ? support::Row{{1, 0.5}, {2, 0.5}} : support::Row{{2, 1.0}};
      case 3: return a == 0 ? support::Row{{4, 1.0}} : support::Row{{2, 1.0}};
      case 4: return {{3, 1.0}};
      default: return {{s, 1.0}};
    }
  }, [](std::uint32_t s, std::uint32_t) { return s == 1 ? 2.0 : s == 2 ? 1.0 : s == 3 ? 4.0 : 0.0; });
  apsolve::PropertyOptions with_chain = options();
  with_chain.chain_bias = true;
  const PropertyResult mx = apsolve::check_property(m, "Rmax=? [ LRA ]", with_chain);
  CHECK(mx.lower_values[0] <= 1.5);
  CHECK(mx.upper_values[0] >= 1.5);
  CHECK(mx.values[3] == doctest::Approx(2.0).epsilon(1e-8));
  CHECK(mx.upper - mx.lower <= 1e-9);
  const PropertyResult mn = check(m, "Rmin=? [ LRA ]");
  CHECK(mn.values[0] == doctest::Approx(1.0).epsilon(1e-8));
  CHECK(mn.values[3] == doctest::Approx(1.0).epsilon(1e-8));
  CHECK(mn.values[1] == doctest::Approx(2.0).epsilon(1e-8));
  // Classes {1}, {2} and the cycle {3, 4}: no single gain, so no relative values.
  CHECK(mx.recurrent_classes == 3);
  CHECK(std::isnan(mx.policy_gain));
  CHECK(mx.relative_values.empty());
}

TEST_CASE("properties: LRA's relative values solve h + g = r + P h for the policy's unichain chain") {
  // pymdptoolbox's small example: the optimal policy (1, 0) runs 0 -> 1 (reward 10) and
  // 1 -> 0 w.p. 0.8 (reward -1); stationary (4/9, 5/9), g = 35/9, h(0) = 0, h(1) = g - 10.
  const Model small = hand_model(2, 2, [](std::uint32_t s, std::uint32_t a) -> support::Row {
    if (s == 0) return a == 0 ? support::Row{{0, 0.5}, {1, 0.5}} : support::Row{{1, 1.0}};
    return a == 0 ? support::Row{{0, 0.8}, {1, 0.2}} : support::Row{{0, 0.1}, {1, 0.9}};
  }, [](std::uint32_t s, std::uint32_t a) { return s == 0 ? (a == 0 ? 5.0 : 10.0) : (a == 0 ? -1.0 : 2.0); });
  apsolve::PropertyOptions with_chain = options();
  with_chain.chain_bias = true;
  const PropertyResult r = apsolve::check_property(small, "Rmax=? [ LRA ]", with_chain);
  CHECK(r.policy.actions[0] == std::vector<std::uint32_t>{1, 0});
  // Not asked for (the CLI's default): the same enclosure and policy, no chain solved.
  const PropertyResult plain = check(small, "Rmax=? [ LRA ]");
  CHECK(plain.lower == r.lower);
  CHECK(plain.upper == r.upper);
  CHECK(plain.policy.actions == r.policy.actions);
  CHECK(plain.recurrent_classes == 0);
  CHECK(std::isnan(plain.policy_gain));
  CHECK(plain.relative_values.empty());
  CHECK(r.recurrent_classes == 1);
  CHECK(std::abs(r.policy_gain - 35.0 / 9.0) <= 1e-13);
  REQUIRE(r.relative_values.size() == 2);
  CHECK(r.relative_values[0] == 0.0);
  CHECK(std::abs(r.relative_values[1] - (35.0 / 9.0 - 10.0)) <= 1e-13);
  CHECK(r.lower <= r.policy_gain);
  CHECK(r.policy_gain <= r.upper);
  // A periodic chain (0 -> 1 -> 0, rewards 1 and 3), where relative value iteration itself
  // oscillates without the aperiodicity transform: g = 2, h(1) = h(0) + g - 1 = 1.
  const Model cycle = hand_model(2, 1, [](std::uint32_t s, std::uint32_t) -> support::Row { return {{1 - s, 1.0}}; },
                                 [](std::uint32_t s, std::uint32_t) { return s == 0 ? 1.0 : 3.0; });
  const PropertyResult c = apsolve::check_property(cycle, "Rmax=? [ LRA ]", with_chain);
  CHECK(c.recurrent_classes == 1);
  CHECK(std::abs(c.policy_gain - 2.0) <= 1e-14);
  REQUIRE(c.relative_values.size() == 2);
  CHECK(std::abs(c.relative_values[1] - 1.0) <= 1e-14);
  // Other properties leave them unset.
  const PropertyResult f = check(small, "Rmax=? [ C<=3 ]");
  CHECK(f.recurrent_classes == 0);
  CHECK(f.relative_values.empty());
}

TEST_CASE("properties: the long-run average is the limit of (1 - gamma) V_gamma on a unichain model") {
  Model m = ref::random_model(6, {2, 2}, {1, 2}, 6, 0.9999, 7);  // every successor: unichain
  const PropertyResult g = check(m, "Rmax=? [ LRA ]", 1e-10);
  CHECK(g.outcome.converged());
  apsolve::SolveOptions o;
  o.limits.tolerance = 1e-9;
  const apsolve::SolveResult v = apsolve::solve_ap_pi(m, o);
  for (std::uint32_t s = 0; s < m.num_states(); ++s) {
    INFO("state ", s);
    CHECK(std::abs((1 - m.discount) * v.values[s] - g.values[s]) <= 1e-3);
  }
}

TEST_CASE("properties: the bounds contain the reference's value on random models") {
  int checked = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    const auto [m, goal, safe, all] = random_case(seed);
    INFO("seed ", seed);
    const double tol = 1e-8;
    for (bool mx : {true, false}) {
      const std::string dir = mx ? "max" : "min";
      check_contains(check(m, "P" + dir + "=? [ F \"goal\" ]", tol), ref::reach_probability(m, all, goal, mx).values, tol);
      const PropertyResult until = check(m, "P" + dir + "=? [ \"safe\" U \"goal\" ]", tol);
      check_contains(until, ref::reach_probability(m, safe, goal, mx).values, tol);
      // The returned policy attains the value (up to the tolerance), executed as Eq. 4 says.
      const std::vector<double> attained = ref::policy_reach_probability(m, until.policy, safe, goal);
      for (std::uint32_t s = 0; s < m.num_states(); ++s) {
        INFO("policy value of state ", s, ": ", attained[s], " in [", until.lower_values[s], ", ", until.upper_values[s], "]");
        CHECK(attained[s] >= until.lower_values[s] - 1e-7);
        CHECK(attained[s] <= until.upper_values[s] + 1e-7);
      }
      check_contains(check(m, "R" + dir + "=? [ F \"goal\" ]", tol), ref::reach_reward(m, goal, mx).values, tol);
      check_contains(check(m, "R" + dir + "=? [ F \"goal\" | \"safe\" ]", tol),
                     ref::reach_reward(m, [&] { auto g = goal; for (std::size_t s = 0; s < g.size(); ++s) g[s] |= safe[s]; return g; }(), mx).values, tol);
      for (std::uint32_t k : {0u, 1u, 4u, 9u}) {
        const std::string ks = std::to_string(k);
        check_contains(check(m, "P" + dir + "=? [ \"safe\" U<=" + ks + " \"goal\" ]"),
                       ref::bounded(m, safe, goal, k, false, mx).values, 1e-12);
        check_contains(check(m, "R" + dir + "=? [ C<=" + ks + " ]"), ref::bounded(m, all, goal, k, true, mx).values, 1e-12);
      }
      ++checked;
    }
  }
  CHECK(checked == 24);
}

TEST_CASE("properties: C<=k with a discount and terminal reward is the discounted optimum's backward induction") {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    for (const std::vector<std::uint32_t>& c : {std::vector<std::uint32_t>{1, 1}, std::vector<std::uint32_t>{2, 3}}) {
      const Model m = ref::random_model(6, {2, 2}, c, 3, 0.9, seed);
      const std::vector<double> vstar = ref::augmented_optimum(m);  // phase 0, independent
      double rmax = 0.0;
      for (double r : m.reward) rmax = std::max(rmax, std::abs(r));
      const std::uint32_t L = m.period();
      apsolve::PropertyOptions o = options(1e-9);
      o.horizon.discount = 0.9;
      o.horizon.keep_values = true;
      // L = 1: V* is the fixed point, so with terminal V* every step's value is V*. L > 1: from
      // terminal 0, k steps come within 0.9^k max|R| / (1 - 0.9) of V* at phase 0.
      if (L == 1) o.horizon.terminal = vstar;
      const std::uint32_t k = L == 1 ? 7 : 300;
      const PropertyResult r = apsolve::check_property(m, "Rmax=? [ C<=" + std::to_string(k) + " ]", o);
      INFO("seed ", seed, " L ", L);
      REQUIRE(r.step_values.size() == k + 1);
      for (std::uint32_t i = 0; i <= k; ++i)
        CHECK(r.step_values[i].size() == std::uint64_t{m.num_states()} * m.schedule.fixed_count(i % L));
      const double slack = L == 1 ? 1e-12 * rmax / 0.1 : std::pow(0.9, k) * rmax / 0.1 + 1e-12;
      for (std::uint32_t s = 0; s < m.num_states(); ++s) {
        CHECK(std::abs(r.step_values[0][s] - vstar[s]) <= slack);
        CHECK(r.values[s] == r.step_values[0][s]);
        if (L == 1)
          for (std::uint32_t i = 1; i <= k; ++i) CHECK(std::abs(r.step_values[i][s] - vstar[s]) <= slack);
      }
      if (L > 1) CHECK(std::all_of(r.step_values[k].begin(), r.step_values[k].end(), [](double v) { return v == 0.0; }));
    }
  }
  // PRISM's C<=k is the default; the options apply to C<=k only and are checked.
  const Model m = ref::random_model(4, {2}, {1}, 2, 0.9, 1);
  apsolve::PropertyOptions o;
  CHECK(apsolve::check_property(m, "Rmax=? [ C<=3 ]", o).step_values.empty());
  o.horizon.discount = 0.5;
  CHECK_THROWS_WITH_AS(apsolve::check_property(m, "Rmax=? [ LRA ]", o),
                       doctest::Contains("apply to R[C<=k] only"), std::invalid_argument);
  o.horizon.discount = 0.0;
  CHECK_THROWS_WITH_AS(apsolve::check_property(m, "Rmax=? [ C<=3 ]", o), doctest::Contains("(0, 1]"),
                       std::invalid_argument);
  o.horizon.discount = 1.0, o.horizon.terminal = {1.0, 2.0};
  CHECK_THROWS_WITH_AS(apsolve::check_property(m, "Rmax=? [ C<=3 ]", o), doctest::Contains("one value per state (4)"),
                       std::invalid_argument);
}

TEST_CASE("properties: Pmin <= Pmax, bounded values rise in k to the unbounded one") {
  for (std::uint64_t seed = 20; seed < 26; ++seed) {
    const Model m = property_model(7, {2, 3}, {2, 3}, 3, seed);
    INFO("seed ", seed);
    const PropertyResult mx = check(m, "Pmax=? [ F \"goal\" ]", 1e-10), mn = check(m, "Pmin=? [ F \"goal\" ]", 1e-10);
    for (std::uint32_t s = 0; s < m.num_states(); ++s) CHECK(mn.lower_values[s] <= mx.upper_values[s]);
    for (const char* dir : {"max", "min"}) {
      const PropertyResult unbounded = std::string(dir) == "max" ? mx : mn;
      double last = 0.0;
      for (std::uint32_t k = 0; k <= 300; k += 20) {
        const PropertyResult b = check(m, std::string("P") + dir + "=? [ F<=" + std::to_string(k) + " \"goal\" ]");
        CHECK(b.result >= last);
        CHECK(b.result <= unbounded.upper + 1e-12);
        last = b.result;
      }
      CHECK(last >= unbounded.lower - 1e-5);  // 300 steps on these models: within 1e-5
    }
  }
}

TEST_CASE("properties: coarser persistence never helps the maximising side") {
  for (std::uint64_t seed = 40; seed < 46; ++seed) {
    INFO("seed ", seed);
    const Model fine = property_model(6, {2, 2}, {1, 2}, 2, seed);
    Model coarse = fine;  // every c'_k a multiple of c_k
    coarse.factors[0].persistence = 2, coarse.factors[1].persistence = 4;
    coarse.rebuild_schedule();
    for (const char* p : {"Pmax=? [ F \"goal\" ]", "Pmax=? [ \"safe\" U<=6 \"goal\" ]", "Rmax=? [ C<=8 ]",
                          "Rmax=? [ LRA ]"}) {
      INFO(p);
      CHECK(check(coarse, p).lower <= check(fine, p).upper + 1e-12);
    }
    CHECK(check(coarse, "Pmin=? [ F \"goal\" ]").upper >= check(fine, "Pmin=? [ F \"goal\" ]").lower - 1e-12);
  }
}

TEST_CASE("properties: negative rewards are refused for R[F], P=? needs a chain") {
  Model m = figure1();
  m.reward[m.row(1, 2)] = -0.5;
  CHECK(error_column(m, "  Rmin=? [ F \"goal\" ]") == 3);
  CHECK_NOTHROW(check(m, "Rmin=? [ C<=3 ]"));
  // A chain (one joint action) answers P=? and R=?.
  const Model chain = hand_model(3, 1, [](std::uint32_t s, std::uint32_t) -> support::Row {
    return s == 0 ? support::Row{{1, 0.25}, {2, 0.75}} : support::Row{{s, 1.0}};
  }, [](std::uint32_t s, std::uint32_t) { return s == 0 ? 1.0 : 0.0; });
  Model lc = chain;
  lc.labels = {{"b", {1}}};
  CHECK(check(lc, "P=? [ F \"b\" ]").values[0] == doctest::Approx(0.25));
  CHECK(check(lc, "R=? [ C<=5 ]").result == 1.0);
}

TEST_CASE("properties: the solution carries property, result, bounds and inf strings") {
  const Model m = figure1();
  const PropertyResult r = check(m, "Rmax=? [ F \"goal\" ]");
  const apsolve::Solution sol = apsolve::property_solution(m, r);
  const json doc = apsolve::solution_to_json(sol, m);
  CHECK(doc.at("property") == "Rmax=? [ F \"goal\" ]");
  CHECK(doc.at("result") == "inf");
  CHECK(doc.at("bounds") == json{"inf", "inf"});
  CHECK(doc.at("values").at("s0") == "inf");
  CHECK(doc.at("values").at("s3") == 0.0);
  const apsolve::Solution back = apsolve::solution_from_json(doc, "sol.json", m);
  CHECK(std::isinf(back.values[0]));
  CHECK(std::isinf(back.objective));
  const PropertyResult b = check(m, "Pmax=? [ F<=7 \"goal\" ]");
  const json bdoc = apsolve::solution_to_json(apsolve::property_solution(m, b), m);
  CHECK(bdoc.at("bounds") == json{1.0, 1.0});
  CHECK(bdoc.at("step_policy").at("steps").size() == 7);
  CHECK(bdoc.at("step_policy").at("steps").at(4).at("phase") == 4);
}

TEST_CASE("properties: the corpus's label and discount models, through the library") {
  const std::filesystem::path corpus = std::filesystem::path(APSOLVE_SOURCE_DIR) / "tests" / "bad-models";
  const json manifest = apsolve::read_document(corpus / "expected.json");
  int checked = 0;
  for (const json& c : manifest.at("cases")) {
    const std::string file = c.at("file").get<std::string>();
    const std::filesystem::path path = corpus / file;
    INFO(file);
    if (file.starts_with("label")) {
      try {
        apsolve::load_model(path);
        FAIL("accepted");
      } catch (const apsolve::InputError& e) {
        CHECK(e.pointer() == c.at("pointer").get<std::string>());
        CHECK(e.problem().find(c.at("message").get<std::string>()) != std::string::npos);
      }
      ++checked;
    } else if (file == "discount-missing.json" || file == "discount-one.json") {
      const Model m = apsolve::load_model(path);  // valid for properties
      CHECK(!m.has_discount);
      try {
        apsolve::require_discount(m, path.string());
        FAIL("accepted");
      } catch (const apsolve::InputError& e) {
        CHECK(e.pointer() == c.at("pointer").get<std::string>());
        CHECK(e.problem().find(c.at("message").get<std::string>()) != std::string::npos);
      }
      ++checked;
    }
  }
  CHECK(checked == 6);
}

// apsolve simulate on a property: the returned policy (one rule per step where bounded), run
// from phase 0, estimates the property; the exact value lies in the 95% interval (fixed seeds).
TEST_CASE("properties: simulating the returned policy agrees with the exact value") {
  using apsolve::SimulationVerdict;
  const auto simulate = simulate_stored;
  auto verdict = [](const apsolve::SimulationResult& s, const PropertyResult& r) {
    return apsolve::property_simulation_verdict(s, r.lower, r.upper);
  };
  // Figure 1 under (2, 3): deterministic, so every estimate is exact.
  const Model f = figure1();
  for (const char* p : {"Pmax=? [ F<=6 \"goal\" ]", "Pmax=? [ F<=5 \"goal\" ]", "Rmax=? [ C<=10 ]",
                        "Pmax=? [ F \"goal\" ]", "Rmin=? [ F \"goal\" ]", "Rmax=? [ F \"goal\" ]"}) {
    INFO(p);
    const PropertyResult r = check(f, p);
    const apsolve::SimulationResult s = simulate(f, r, 100, 1);
    CHECK(s.episodes == 4000);
    CHECK(verdict(s, r) == SimulationVerdict::agrees);
    if (!std::isinf(r.result)) CHECK(s.mean == doctest::Approx(r.result).epsilon(1e-12));
  }
  CHECK(simulate(f, check(f, "Rmax=? [ C<=10 ]"), 100, 1).mean == 4.0);  // s3 from step 6 on
  // The long-run average over H steps: reward 1 once in s3 (from step 6 at the earliest), so the
  // mean of 100 steps is below the gain 1, outside the plain interval of a deterministic run,
  // and the horizon's bias is not bounded a priori: inconclusive.
  const PropertyResult lra = check(f, "Rmax=? [ LRA ]");
  const apsolve::SimulationResult slra = simulate(f, lra, 100, 1);
  CHECK(slra.mean > 0.85);
  CHECK(slra.mean <= 0.94);
  CHECK(slra.std_error == 0.0);
  CHECK(verdict(slra, lra) == SimulationVerdict::inconclusive);
  // A step policy's rules are its own: F<=6's rules cut at 5 steps do not reach the goal.
  {
    PropertyResult r6 = check(f, "Pmax=? [ F<=6 \"goal\" ]");
    const PropertyResult r5 = check(f, "Pmax=? [ F<=5 \"goal\" ]");
    r6.property = r5.property;
    CHECK(simulate(f, r6, 100, 1).mean == 0.0);
  }

  // Random models: stochastic estimates, each exact value inside its interval.
  int agreed = 0, checked = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const Model m = property_model(6, {2, 2}, seed % 2 ? std::vector<std::uint32_t>{2, 3} : std::vector<std::uint32_t>{1, 2},
                                   2 + seed % 2, seed);
    for (const std::string& p : simulated_properties()) {
      INFO("seed ", seed, ": ", p);
      const PropertyResult r = check(m, p);
      const apsolve::SimulationResult s = simulate(m, r, 400, 100 + seed);
      const SimulationVerdict v = verdict(s, r);
      agreed += v == SimulationVerdict::agrees;
      ++checked;
      if (!std::isinf(r.result) && !std::isinf(s.bias_high) && s.std_error > 0) {  // a wrong value is caught
        CHECK(apsolve::property_simulation_verdict(s, s.ci_high + s.bias_high + 0.05, s.ci_high + s.bias_high + 0.05) ==
              SimulationVerdict::disagrees);
        CHECK(apsolve::property_simulation_verdict(s, s.ci_low - 0.05, s.ci_low - 0.05) == SimulationVerdict::disagrees);
      }
    }
  }
  // Each interval covers with probability 0.95 (the unbounded ones' horizon bias is below 1e-9
  // here: 400 steps); allow two misses in 40.
  CHECK(checked == 40);
  CHECK(agreed >= 38);
}
