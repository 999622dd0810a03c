// ap-solution/1: the documented policy layout, write -> read round trips, and the checks
// that tie a solution to its model.
#include <filesystem>
#include <limits>
#include <optional>
#include <string>

#include <doctest/doctest.h>
#include <unistd.h>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Three factors with persistences 1, 2, 3: L = 6 and phases with 1, 2, 3 and 6 fixed parts.
apsolve::Model solution_model() {
  return apsolve::model_from_json(json::parse(R"({
    "format": "fa-mdp/1", "name": "three", "discount": 0.95, "states": ["p", "q", "r"],
    "factors": [{"name": "u", "values": 2}, {"name": "v", "values": ["a", "b"], "persistence": 2},
                {"name": "w", "values": 3, "persistence": 3}],
    "initial": {"p": 0.5, "q": 0.5},
    "transitions": [{"state": "*", "action": "*", "next": {"q": 0.5, "r": 0.5}, "reward": 1}]})"),
                                  "three.json");
}

apsolve::Solution sample_solution(const apsolve::Model& m) {
  apsolve::Solution s;
  s.model = m.name;
  s.method = "ap-pi";
  s.converged = true;
  s.objective = 12.5;
  s.values = {10.0, 15.0, -0.125};
  s.error_bound = 1e-7;
  std::vector<std::uint32_t> pi{3, 7, 11};
  s.policy = apsolve::stationary_policy(m.schedule, pi);
  s.seconds = 0.25;
  s.iterations = 17;
  s.extra["statistics"] = {{"sweeps", 4}, {"backups", 1234}};
  return s;
}

std::optional<apsolve::InputError> error_of(const json& doc, const apsolve::Model& m) {
  try {
    apsolve::solution_from_json(doc, "sol.json", m);
  } catch (const apsolve::InputError& e) {
    return e;
  }
  return std::nullopt;
}

void expect_error(const json& doc, const apsolve::Model& m, const std::string& pointer,
                  const std::string& fragment) {
  const auto e = error_of(doc, m);
  REQUIRE_MESSAGE(e.has_value(), "no InputError");
  CHECK_MESSAGE(e->pointer() == pointer, e->what());
  CHECK_MESSAGE(std::string(e->what()).find(fragment) != std::string::npos, e->what());
}

}  // namespace

TEST_CASE("format: solution documents carry the contract keys and the policy layout") {
  const apsolve::Model m = solution_model();
  const apsolve::Solution s = sample_solution(m);
  const json doc = apsolve::solution_to_json(s, m);
  for (const char* key : {"format", "model", "method", "discount", "persistence", "period",
                          "converged", "objective", "values", "error_bound", "policy", "seconds",
                          "iterations", "state_order", "statistics"})
    CHECK_MESSAGE(doc.contains(key), key);
  CHECK(doc["format"] == "ap-solution/1");
  CHECK(doc["persistence"] == json::array({1, 2, 3}));
  CHECK(doc["period"] == 6);
  CHECK(doc["values"]["r"] == -0.125);
  CHECK(doc["state_order"] == json::array({"p", "q", "r"}));
  const json& policy = doc["policy"];
  CHECK(policy["layout"] == "phase-state-fixed");
  REQUIRE(policy["phases"].size() == 6);
  const json& p1 = policy["phases"][1];  // u free; v, w fixed: X = 2 * 3
  CHECK(p1["phase"] == 1);
  CHECK(p1["free_factors"] == json::array({"u"}));
  CHECK(p1["fixed_factors"] == json::array({"v", "w"}));
  CHECK(p1["fixed_count"] == 6);
  CHECK(policy["phases"][0]["fixed_count"] == 1);
  CHECK(policy["phases"][0]["fixed_factors"] == json::array());
  for (std::uint32_t t = 0; t < 6; ++t) {
    const std::uint32_t X = m.schedule.fixed_count(t);
    const json& actions = policy["phases"][t]["actions"];
    REQUIRE(actions.size() == 3);
    for (std::uint32_t st = 0; st < 3; ++st) {
      REQUIRE(actions[st].size() == X);
      for (std::uint32_t x = 0; x < X; ++x)
        CHECK(actions[st][x] == s.policy.actions[t][st * X + x]);
    }
  }
}

TEST_CASE("format: solution write then read round-trips") {
  const apsolve::Model m = solution_model();
  apsolve::Solution s = sample_solution(m);
  const fs::path dir = fs::temp_directory_path() / ("apsolve-format-sol-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  for (const char* name : {"sol.json", "sol.cbor", "sol.msgpack"}) {
    apsolve::write_document(apsolve::solution_to_json(s, m), dir / name);
    const apsolve::Solution back = apsolve::load_solution(dir / name, m);
    CHECK(back.model == "three");
    CHECK(back.method == "ap-pi");
    CHECK(back.discount == m.discount);
    CHECK(back.persistence == std::vector<std::uint32_t>{1, 2, 3});
    CHECK(back.period == 6);
    CHECK(back.converged);
    CHECK(back.objective == s.objective);
    CHECK(back.states == m.states);
    CHECK(back.values == s.values);
    CHECK(back.error_bound == s.error_bound);
    CHECK(back.policy.actions == s.policy.actions);
    CHECK(back.seconds == s.seconds);
    CHECK(back.iterations == 17);
    CHECK(back.extra == json{{"statistics", {{"sweeps", 4}, {"backups", 1234}}}});
  }
  s.error_bound.reset();
  s.converged = false;
  const json doc = apsolve::solution_to_json(s, m);
  CHECK(doc["error_bound"].is_null());
  const apsolve::Solution back = apsolve::solution_from_json(doc, "x", m);
  CHECK_FALSE(back.error_bound.has_value());
  CHECK_FALSE(back.converged);
  s.error_bound = std::numeric_limits<double>::infinity();
  CHECK(apsolve::solution_to_json(s, m)["error_bound"].is_null());
  fs::remove_all(dir);
}

TEST_CASE("format: a solution that does not fit its model is refused") {
  const apsolve::Model m = solution_model();
  const json good = apsolve::solution_to_json(sample_solution(m), m);
  CHECK_NOTHROW(apsolve::solution_from_json(good, "sol.json", m));
  json doc = good;
  doc["format"] = "ap-solution/2";
  expect_error(doc, m, "/format", "must be the string \"ap-solution/1\"");
  doc = good;
  doc["period"] = 3;
  expect_error(doc, m, "/period", "period 3 differs from the model's period 6");
  doc = good;
  doc["persistence"][2] = 6;
  expect_error(doc, m, "/persistence/2", "persistence 6 differs from the model's 3 for factor \"w\"");
  doc = good;
  doc["discount"] = 0.9;
  expect_error(doc, m, "/discount", "differs from the model's");
  doc = good;
  doc["values"].erase("q");
  expect_error(doc, m, "/values", "no value for state \"q\"");
  doc = good;
  doc["values"]["zz"] = 1.0;
  expect_error(doc, m, "/values/zz", "unknown state name \"zz\"");
  doc = good;
  doc["values"]["p"] = "1";
  expect_error(doc, m, "/values/p", "a value must be a finite number");
  doc = good;
  doc["state_order"] = {"q", "p", "r"};
  expect_error(doc, m, "/state_order/0", "state 0 is \"p\" in the model");
  doc = good;
  doc["error_bound"] = -1.0;
  expect_error(doc, m, "/error_bound", "must not be negative");
  doc = good;
  doc.erase("seconds");
  expect_error(doc, m, "/seconds", "required key is missing");
  doc = good;
  doc["policy"]["layout"] = "flat";
  expect_error(doc, m, "/policy/layout", "layout must be the string \"phase-state-fixed\"");
  doc = good;
  doc["policy"]["phases"].erase(5);
  expect_error(doc, m, "/policy/phases", "the policy has 5 phases, the model's period is 6");
  doc = good;
  doc["policy"]["phases"][1]["actions"][2].erase(0);
  expect_error(doc, m, "/policy/phases/1/actions/2", "5 actions are given, phase 1 has 6 fixed parts");
  doc = good;
  doc["policy"]["phases"][1]["actions"].erase(0);
  expect_error(doc, m, "/policy/phases/1/actions", "one per state (3) is required");
  doc = good;
  // Phase 1 keeps v and w: entry x = 0 must have v = a, w = 0; action 1 sets w = 1.
  doc["policy"]["phases"][1]["actions"][0][0] = 1;
  expect_error(doc, m, "/policy/phases/1/actions/0/0", "changes a factor that is fixed at phase 1");
  doc = good;
  doc["policy"]["phases"][0]["actions"][0][0] = 12;
  expect_error(doc, m, "/policy/phases/0/actions/0/0", "a joint action must be an integer from 0 to 11");
  doc = good;
  doc["policy"]["phases"][2]["fixed_factors"] = {"u"};
  expect_error(doc, m, "/policy/phases/2/fixed_factors", "the fixed factors do not match");
  doc = good;
  doc["policy"]["phases"][2]["phase"] = 3;
  expect_error(doc, m, "/policy/phases/2/phase", "phase 3 is listed at position 2");
}

TEST_CASE("format: solution_to_json refuses inconsistent solutions") {
  const apsolve::Model m = solution_model();
  apsolve::Solution s = sample_solution(m);
  s.extra["values"] = 1;
  CHECK_THROWS_AS(apsolve::solution_to_json(s, m), std::invalid_argument);
  s = sample_solution(m);
  s.values.pop_back();
  CHECK_THROWS_AS(apsolve::solution_to_json(s, m), std::invalid_argument);
  s = sample_solution(m);
  s.policy.actions[1][0] = 1;
  CHECK_THROWS_AS(apsolve::solution_to_json(s, m), std::invalid_argument);
  s = sample_solution(m);
  s.values[0] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(apsolve::solution_to_json(s, m), std::invalid_argument);
}
