// fa-mdp/1 loader: every class of violation gives one InputError naming the file, the JSON
// Pointer and the problem; sizes over the limits are refused before allocating.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <string>

#include <doctest/doctest.h>
#include <unistd.h>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"

namespace {

namespace fs = std::filesystem;
using apsolve::InputError;
using nlohmann::json;

json base_model() {
  return json::parse(R"({
    "format": "fa-mdp/1", "name": "t", "discount": 0.9,
    "states": ["s0", "s1", "s2"],
    "factors": [{"name": "x", "values": 2, "persistence": 2},
                {"name": "y", "values": ["off", "on"]}],
    "transitions": [
      {"state": "s0", "action": [1, "on"], "next": {"s1": 1.0}, "reward": 1.0},
      {"state": "*", "action": "*",
       "next": [{"state": "s2", "prob": 0.5, "reward": 2.0}, {"state": 0, "prob": 0.5}]}
    ]})");
}

std::optional<InputError> error_of(const json& doc, const apsolve::LoadOptions& options = {}) {
  try {
    apsolve::model_from_json(doc, "m.json", options);
  } catch (const InputError& e) {
    return e;
  }
  return std::nullopt;
}

void expect_error(const json& doc, const std::string& pointer, const std::string& fragment) {
  const auto e = error_of(doc);
  REQUIRE_MESSAGE(e.has_value(), "no InputError for " << doc.dump());
  CHECK(e->file() == "m.json");
  CHECK_MESSAGE(e->pointer() == pointer, e->what());
  CHECK_MESSAGE(std::string(e->what()).find(fragment) != std::string::npos, e->what());
}

// Writes bytes to a fresh file with the given ending and loads it.
std::optional<InputError> file_error(const std::string& ending, const std::vector<std::uint8_t>& bytes) {
  static int counter = 0;
  const fs::path path = fs::temp_directory_path() /
                        ("apsolve-format-errors-" + std::to_string(::getpid()) + "-" +
                         std::to_string(counter++) + ending);
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  std::optional<InputError> result;
  try {
    apsolve::load_model(path);
  } catch (const InputError& e) {
    result = e;
  }
  fs::remove(path);
  return result;
}

}  // namespace

TEST_CASE("format: the base model of the error tests is valid") {
  const apsolve::Model m = apsolve::model_from_json(base_model(), "m.json");
  CHECK(m.num_states() == 3);
  CHECK(m.num_actions() == 4);
  CHECK(m.period() == 2);
}

TEST_CASE("format: message form is FILE: at POINTER: PROBLEM") {
  json doc = base_model();
  doc["discount"] = 1.5;  // (exactly 1, or none, is a model for undiscounted properties)
  const auto e = error_of(doc);
  REQUIRE(e);
  CHECK(std::string(e->what()) == "m.json: at /discount: discount must satisfy 0 <= discount < 1, got 1.5");
  CHECK(e->problem() == "discount must satisfy 0 <= discount < 1, got 1.5");
}

TEST_CASE("format: bad syntax names the location") {
  const std::string text = R"({"format": "fa-mdp/1", "factors": [{"values": [1, 2, x]}]})";
  const auto e = file_error(".json", std::vector<std::uint8_t>(text.begin(), text.end()));
  REQUIRE(e);
  CHECK(e->pointer() == "/factors/0/values/2");
  CHECK(std::string(e->what()).find("syntax error") != std::string::npos);
  CHECK(std::string(e->what()).find("line 1") != std::string::npos);
  const std::string truncated = R"({"format": "fa-mdp/1")";
  const auto t = file_error(".json", std::vector<std::uint8_t>(truncated.begin(), truncated.end()));
  REQUIRE(t);
  CHECK(std::string(t->what()).find("unexpected end of input") != std::string::npos);
  const auto c = file_error(".cbor", {0xa1, 0x61});  // a map whose key is cut off
  REQUIRE(c);
  CHECK(std::string(c->what()).find("CBOR") != std::string::npos);
}

TEST_CASE("format: a duplicate JSON key is an error, not a silent overwrite") {
  const std::string text = R"({"format": "fa-mdp/1", "discount": 0.9, "states": 2,
    "factors": [{"values": 1}],
    "transitions": [{"state": "*", "action": "*", "next": {"0": 0.5, "1": 0.5, "0": 0.5}}]})";
  const auto e = file_error(".json", std::vector<std::uint8_t>(text.begin(), text.end()));
  REQUIRE(e);
  CHECK(e->pointer() == "/transitions/0/next/0");
  CHECK(std::string(e->what()).find("duplicate key \"0\"") != std::string::npos);
}

TEST_CASE("format: the format string must be exact") {
  json doc = base_model();
  doc["format"] = "fa-mdp/2";
  expect_error(doc, "/format", "must be the string \"fa-mdp/1\", got the string \"fa-mdp/2\"");
  doc["format"] = 1;
  expect_error(doc, "/format", "got the integer 1");
  doc.erase("format");
  expect_error(doc, "/format", "required key is missing");
  expect_error(json::array(), "", "a model must be a JSON object, got a list");
}

TEST_CASE("format: discount out of range, of the wrong type, or NaN from CBOR") {
  json doc = base_model();
  doc["discount"] = -0.1;
  expect_error(doc, "/discount", "0 <= discount < 1, got -0.1");
  doc["discount"] = "0.9";
  expect_error(doc, "/discount", "discount must be a finite number, got the string \"0.9\"");
  doc["discount"] = std::numeric_limits<double>::quiet_NaN();
  const auto nan = file_error(".cbor", json::to_cbor(doc));
  REQUIRE(nan);
  CHECK(nan->pointer() == "/discount");
  CHECK(std::string(nan->what()).find("got the number NaN") != std::string::npos);
  doc["discount"] = std::numeric_limits<double>::infinity();
  const auto inf = file_error(".msgpack", json::to_msgpack(doc));
  REQUIRE(inf);
  CHECK(inf->pointer() == "/discount");
  CHECK(std::string(inf->what()).find("infinity") != std::string::npos);
}

TEST_CASE("format: state lists must hold unique non-empty names") {
  json doc = base_model();
  doc["states"] = {"s0", "s1", "s0"};
  expect_error(doc, "/states/2", "duplicate state name \"s0\" (also state 0)");
  doc["states"] = {"s0", "", "s2"};
  expect_error(doc, "/states/1", "a state name must not be empty");
  doc["states"] = {"s0", 1, "s2"};
  expect_error(doc, "/states/1", "a state name must be a string, got the integer 1");
  doc["states"] = {"s0", "*", "s2"};
  expect_error(doc, "/states/1", "wildcard");
  doc["states"] = json::array();
  expect_error(doc, "/states", "the state list is empty");
  doc["states"] = 0;
  expect_error(doc, "/states", "must be positive");
  doc["states"] = "s0";
  expect_error(doc, "/states", "a positive integer or a list of state names");
  doc["states"] = 3.0;
  expect_error(doc, "/states", "got the number 3");
}

TEST_CASE("format: state references must exist") {
  json doc = base_model();
  doc["transitions"][0]["state"] = "s9";
  expect_error(doc, "/transitions/0/state", "unknown state name \"s9\"");
  doc["transitions"][0]["state"] = 3;
  expect_error(doc, "/transitions/0/state",
               "state index 3 is out of range: the model has 3 states (indices 0 to 2)");
  doc["transitions"][0]["state"] = -1;
  expect_error(doc, "/transitions/0/state", "state index -1 is out of range");
  doc["transitions"][0]["state"] = true;
  expect_error(doc, "/transitions/0/state", "an integer index or a state name, got true");
  doc = base_model();
  doc["transitions"][1]["next"][1]["state"] = 7;
  expect_error(doc, "/transitions/1/next/1/state", "state index 7 is out of range");
  doc["transitions"][1]["next"][1]["state"] = "*";
  expect_error(doc, "/transitions/1/next/1/state", "must be one state");
  doc = base_model();
  doc["transitions"][0]["next"] = {{"a/b~c", 1.0}};
  expect_error(doc, "/transitions/0/next/a~1b~0c", "unknown state name \"a/b~c\"");
}

TEST_CASE("format: actions must have one valid entry per factor") {
  json doc = base_model();
  doc["transitions"][0]["action"] = {1};
  expect_error(doc, "/transitions/0/action", "action has 1 entries but the model has 2 factors (x, y)");
  doc["transitions"][0]["action"] = {2, "on"};
  expect_error(doc, "/transitions/0/action/0",
               "value index 2 is out of range for factor \"x\": it has 2 values (indices 0 to 1)");
  doc["transitions"][0]["action"] = {1, "of"};
  expect_error(doc, "/transitions/0/action/1", "unknown value name \"of\" for factor \"y\"");
  doc["transitions"][0]["action"] = {"2", "on"};
  expect_error(doc, "/transitions/0/action/0", "(its values are named \"0\" to \"1\")");
  doc["transitions"][0]["action"] = {1, nullptr};
  expect_error(doc, "/transitions/0/action/1", "got null");
  doc["transitions"][0]["action"] = "on";
  expect_error(doc, "/transitions/0/action", "action must be \"*\" or a list");
}

TEST_CASE("format: probabilities must be finite, non-negative and sum to 1") {
  json doc = base_model();
  doc["transitions"][0]["next"] = {{"s1", -0.5}, {"s2", 1.5}};
  expect_error(doc, "/transitions/0/next/s1", "a probability must not be negative, got -0.5");
  doc["transitions"][0]["next"] = {{"s1", 0.5}, {"s2", 0.25}};
  expect_error(doc, "/transitions/0/next", "the probabilities sum to 0.75 instead of 1");
  doc["transitions"][0]["next"] = {{"s1", 1.0 + 1e-8}};
  expect_error(doc, "/transitions/0/next", "instead of 1");
  doc["transitions"][0]["next"] = {{"s1", 1.0 + 1e-10}};  // within the tolerance
  CHECK_FALSE(error_of(doc));
  doc["transitions"][0]["next"] = {{"s1", "1"}};
  expect_error(doc, "/transitions/0/next/s1", "a probability must be a finite number, got the string");
  doc["transitions"][0]["next"] = json::object();
  expect_error(doc, "/transitions/0/next", "next lists no successor state");
  doc["transitions"][0]["next"] = 1;
  expect_error(doc, "/transitions/0/next", "next must be an object state -> probability or a list");
  doc = base_model();
  doc["transitions"][1]["next"][0].erase("prob");
  expect_error(doc, "/transitions/1/next/0/prob", "required key is missing");
  doc["transitions"][1]["next"][0] = 0.5;
  expect_error(doc, "/transitions/1/next/0", "a successor must be an object");
}

TEST_CASE("format: a successor may appear once per rule") {
  json doc = base_model();
  doc["transitions"][1]["next"] = json::parse(
      R"([{"state": "s1", "prob": 0.5}, {"state": "s2", "prob": 0.25}, {"state": 1, "prob": 0.25}])");
  expect_error(doc, "/transitions/1/next/2", "successor \"s1\" appears twice in this rule (also entry 0)");
}

TEST_CASE("format: non-finite rewards from CBOR and MessagePack are refused") {
  json doc = base_model();
  doc["transitions"][0]["reward"] = std::numeric_limits<double>::quiet_NaN();
  const auto cbor = file_error(".cbor", json::to_cbor(doc));
  REQUIRE(cbor);
  CHECK(cbor->pointer() == "/transitions/0/reward");
  CHECK(std::string(cbor->what()).find("reward must be a finite number, got the number NaN") !=
        std::string::npos);
  doc = base_model();
  doc["transitions"][1]["next"][0]["reward"] = -std::numeric_limits<double>::infinity();
  const auto mpk = file_error(".mpk", json::to_msgpack(doc));
  REQUIRE(mpk);
  CHECK(mpk->pointer() == "/transitions/1/next/0/reward");
  CHECK(std::string(mpk->what()).find("-infinity") != std::string::npos);
  doc = base_model();
  doc["transitions"][0]["reward"] = "1";
  expect_error(doc, "/transitions/0/reward", "reward must be a finite number, got the string \"1\"");
  doc["transitions"][0]["reward"] = 1e308;
  doc["transitions"][0]["next"] = json::parse(R"([{"state": 0, "prob": 1, "reward": 1e308}])");
  expect_error(doc, "/transitions/0/next", "expected reward of this rule overflows");
}

TEST_CASE("format: a pair no rule matches is named in the message") {
  json doc = base_model();
  doc["transitions"].erase(1);
  expect_error(doc, "/transitions",
               "no rule matches state \"s0\" with action (x=0, y=off) (11 of the 12 (state, action) "
               "pairs are not covered");
  doc["transitions"] = json::array();
  expect_error(doc, "/transitions", "12 of the 12");
  doc = base_model();
  doc["transitions"][1]["state"] = "s0";
  expect_error(doc, "/transitions", "no rule matches state \"s1\" with action (x=0, y=off)");
  doc["transitions"][1] = json::parse(R"({"state": "*", "action": [0, "*"], "next": {"s0": 1}})");
  expect_error(doc, "/transitions", "no rule matches state \"s0\" with action (x=1, y=off)");
}

TEST_CASE("format: factors, persistence and the period") {
  json doc = base_model();
  doc["factors"][0]["persistence"] = 0;
  expect_error(doc, "/factors/0/persistence", "persistence must be an integer from 1 to 1048576, got the integer 0");
  doc["factors"][0]["persistence"] = 1.5;
  expect_error(doc, "/factors/0/persistence", "got the number 1.5");
  doc["factors"][0]["persistence"] = "2";
  expect_error(doc, "/factors/0/persistence", "got the string \"2\"");
  doc = base_model();
  doc["factors"] = json::parse(R"([{"values": 2, "persistence": 1024}, {"values": 2, "persistence": 1023},
                                   {"values": 2, "persistence": 1021}])");
  doc["transitions"] = json::parse(R"([{"state": "*", "action": "*", "next": {"s0": 1}}])");
  expect_error(doc, "/factors", "the period L = lcm(persistence) exceeds the limit of 1048576");
  doc["factors"] = json::parse(R"([{"values": 65536}, {"values": 65536}])");
  expect_error(doc, "/factors", "the joint action count exceeds the limit");
  doc["factors"] = json::array();
  expect_error(doc, "/factors", "at least one action factor is required");
  doc["factors"] = json::parse(R"([{"values": 0}])");
  expect_error(doc, "/factors/0/values", "a factor needs at least one value");
  doc["factors"] = json::parse(R"([{"values": ["a", "b", "a"]}])");
  expect_error(doc, "/factors/0/values/2", "duplicate value name \"a\" (also value 0)");
  doc["factors"] = json::parse(R"([{"values": ["a", ""]}])");
  expect_error(doc, "/factors/0/values/1", "must not be empty");
  doc["factors"] = json::parse(R"([{"values": "2"}])");
  expect_error(doc, "/factors/0/values", "a positive integer or a list of value names, got the string");
  doc["factors"] = json::parse(R"([{"name": "x", "values": 2}, {"name": "x", "values": 2}])");
  expect_error(doc, "/factors/1/name", "duplicate factor name \"x\" (also factor 0)");
  doc["factors"] = json::parse(R"([{"name": 3, "values": 2}])");
  expect_error(doc, "/factors/0/name", "a factor name must be a string, got the integer 3");
  doc["factors"] = json::parse(R"({"x": 2})");
  expect_error(doc, "/factors", "factors must be a list, got an object");
}

TEST_CASE("format: unknown keys in rules, successors and factors are typos") {
  json doc = base_model();
  doc["transitions"][0]["rewards"] = 1.0;
  expect_error(doc, "/transitions/0/rewards",
               "unknown key \"rewards\" in a rule (allowed: state, action, next, reward)");
  doc = base_model();
  doc["transitions"][1]["next"][0]["probability"] = 0.5;
  expect_error(doc, "/transitions/1/next/0/probability", "unknown key \"probability\" in a successor");
  doc = base_model();
  doc["factors"][0]["persistance"] = 2;
  expect_error(doc, "/factors/0/persistance", "unknown key \"persistance\" in a factor");
  doc = base_model();
  doc["generator"] = {{"seed", 7}};  // top-level metadata is allowed
  CHECK_FALSE(error_of(doc));
}

TEST_CASE("format: wrong types in the other places") {
  json doc = base_model();
  doc["name"] = 5;
  expect_error(doc, "/name", "name must be a string, got the integer 5");
  doc = base_model();
  doc["description"] = json::array();
  expect_error(doc, "/description", "description must be a string, got a list");
  doc = base_model();
  doc["transitions"] = json::object();
  expect_error(doc, "/transitions", "transitions must be a list, got an object");
  doc = base_model();
  doc["transitions"][0] = "s0";
  expect_error(doc, "/transitions/0", "a rule must be an object, got the string \"s0\"");
  doc = base_model();
  doc["transitions"][0].erase("next");
  expect_error(doc, "/transitions/0/next", "required key is missing");
  doc = base_model();
  doc["factors"][1] = 2;
  expect_error(doc, "/factors/1", "a factor must be an object, got the integer 2");
  doc = base_model();
  doc["discount"] = json::array();
  expect_error(doc, "/discount", "discount must be a finite number");
}

TEST_CASE("format: a bad initial distribution") {
  json doc = base_model();
  doc["initial"] = {{"s0", 0.5}};
  expect_error(doc, "/initial", "the initial probabilities sum to 0.5 instead of 1");
  doc["initial"] = {{"s9", 1.0}};
  expect_error(doc, "/initial/s9", "unknown state name \"s9\"");
  doc["initial"] = {{"s0", -1.0}, {"s1", 2.0}};
  expect_error(doc, "/initial/s0", "must not be negative");
  doc["initial"] = {1.0, 0.0, 0.0};
  expect_error(doc, "/initial", "initial (an object state -> probability) must be an object, got a list");
  doc["initial"] = {{"*", 1.0}};
  expect_error(doc, "/initial/*", "not allowed here");
}

TEST_CASE("format: sizes over the limits are refused at once") {
  json doc = base_model();
  doc["transitions"] = json::parse(R"([{"state": "*", "action": "*", "next": {"0": 1}}])");
  const auto start = std::chrono::steady_clock::now();
  doc["states"] = 1000000000000ull;
  expect_error(doc, "/states", "1000000000000 states exceed the limit of 4294967294");
  // Under the state limit but far over any memory budget: ResourceError before allocating.
  doc["states"] = 4000000000ull;
  apsolve::LoadOptions small;
  small.memory_limit = 1ull << 30;
  CHECK_THROWS_AS(apsolve::model_from_json(doc, "m.json", small), apsolve::ResourceError);
  doc["factors"] = json::parse(R"([{"values": 65536}, {"values": 16384}])");
  expect_error(doc, "", "(state, action) pairs exceed the limit of 1099511627776");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  CHECK(seconds < 1.0);

  // The second guard: successor counts known, the nonzeros over the budget.
  doc = json::parse(R"({"format": "fa-mdp/1", "discount": 0.5, "states": 1000,
                        "factors": [{"values": 1}], "transitions": []})");
  json rule = {{"state", "*"}, {"action", "*"}, {"next", json::object()}};
  for (int s = 0; s < 1000; ++s) rule["next"][std::to_string(s)] = 0.001;
  doc["transitions"].push_back(rule);
  apsolve::LoadOptions one_mib;
  one_mib.memory_limit = 1ull << 20;  // the arrays before the nonzeros take ~70 KiB
  try {
    apsolve::model_from_json(doc, "m.json", one_mib);
    FAIL("no ResourceError");
  } catch (const apsolve::ResourceError& e) {
    CHECK(e.bytes_needed() > 12'000'000);
    CHECK(e.bytes_allowed() == one_mib.memory_limit);
    CHECK(std::string(e.what()).find("m.json") != std::string::npos);
  }
  CHECK_NOTHROW(apsolve::model_from_json(doc, "m.json"));
}

TEST_CASE("format: nesting depth is bounded") {
  std::string text = R"({"format": "fa-mdp/1", "x": )";
  text += std::string(1000, '[') + std::string(1000, ']') + "}";
  const auto e = file_error(".json", std::vector<std::uint8_t>(text.begin(), text.end()));
  REQUIRE(e);
  CHECK(std::string(e->what()).find("nesting deeper than 256 levels") != std::string::npos);
  CHECK(e->pointer().starts_with("/x/0/0/0"));
}
