// fa-mdp/1 semantics (first match, wildcards, names vs indices, defaults), the three
// encodings, and write -> load round trips that reproduce every array bit for bit.
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <doctest/doctest.h>
#include <unistd.h>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "reference.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using apsolve::Model;
using nlohmann::json;

using TempDir = support::TempDir;

using support::Row;
using support::row_of;


// Random model with awkward names and doubles: -0.0, subnormals, extremes, explicit zeros.
Model random_model(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Model m;
  m.name = "random";
  m.description = "round trip \"quoted\"";
  m.discount = 0.987654321987;
  for (char c = '0'; c <= '8'; ++c) m.states.push_back(std::string{'s', c});
  m.states.insert(m.states.end(), {"with space", "a/b~c", "\xc3\xbcnicode", "07"});
  m.factors = {{"x", {"lo", "mid", "hi"}, 2}, {"y", {"1", "0"}, 3}};
  m.rebuild_schedule();
  const std::uint32_t S = m.num_states(), A = m.num_actions();
  const double specials[] = {-0.0, 5e-324, 1e-300, 1.7976931348623157e308 / 4, -123.456, 0.1};
  apsolve::TransitionBuilder b;
  for (std::uint32_t s = 0; s < S; ++s) {
    for (std::uint32_t a = 0; a < A; ++a) {
      std::vector<std::uint32_t> cols;
      for (std::uint32_t c = 0; c < S; ++c)
        if (unit(rng) < 0.3) cols.push_back(c);
      if (cols.empty()) cols.push_back(s);
      std::vector<double> w(cols.size());
      double total = 0.0;
      for (double& x : w) total += (x = unit(rng) < 0.1 ? 0.0 : unit(rng));
      if (total == 0.0) w[0] = total = 1.0;
      Row row;
      for (std::size_t i = 0; i < cols.size(); ++i) row.emplace_back(cols[i], w[i] / total);
      b.add_row(row);
      m.reward.push_back(unit(rng) < 0.3 ? specials[rng() % 6] : (unit(rng) - 0.5) * 1e3);
    }
    b.end_state();
  }
  m.transitions = b.finish();
  m.initial.assign(S, 0.0);
  double total = 0.0;
  for (std::uint32_t s = 0; s < S; s += 2) total += (m.initial[s] = unit(rng));
  for (std::uint32_t s = 0; s < S; s += 2) m.initial[s] /= total;
  m.check_consistency();
  return m;
}

}  // namespace

TEST_CASE("format: first matching rule wins, wildcards cover the rest") {
  const json doc = json::parse(R"({
    "format": "fa-mdp/1", "discount": 0.5, "states": ["a", "b", "c"],
    "factors": [{"name": "x", "values": 2}, {"name": "y", "values": ["off", "on"], "persistence": 2}],
    "initial": {"b": 0.25, "c": 0.75},
    "transitions": [
      {"state": "b", "action": [1, "on"], "next": {"c": 1}, "reward": 5},
      {"state": "*", "action": ["*", "on"], "reward": 1,
       "next": [{"state": "a", "prob": 0.25, "reward": 4}, {"state": "b", "prob": 0.75}]},
      {"state": 1, "action": "*", "next": {"c": 0.5, "a": 0.5}, "reward": -1},
      {"state": "*", "action": "*", "next": {"a": 1}},
      {"state": "a", "action": "*", "next": {"b": 1}, "reward": 100}
    ]})");
  const Model m = apsolve::model_from_json(doc, "dir/first-match.json");
  CHECK_NOTHROW(m.check_consistency());
  CHECK(m.name == "first-match");
  CHECK(m.initial == std::vector<double>{0.0, 0.25, 0.75});
  REQUIRE(m.num_actions() == 4);  // joint index x * 2 + y
  const Row to_a{{0, 1.0}}, mixed{{0, 0.25}, {1, 0.75}}, half{{0, 0.5}, {2, 0.5}}, to_c{{2, 1.0}};
  const Row expected_rows[3][4] = {{to_a, mixed, to_a, mixed},   // a: rules 3, 1, 3, 1
                                   {half, mixed, half, to_c},    // b: rules 2, 1, 2, 0
                                   {to_a, mixed, to_a, mixed}};  // c: rules 3, 1, 3, 1
  const double expected_reward[3][4] = {{0, 2, 0, 2}, {-1, 2, -1, 5}, {0, 2, 0, 2}};
  for (std::uint32_t s = 0; s < 3; ++s)
    for (std::uint32_t a = 0; a < 4; ++a) {
      CAPTURE(s);
      CAPTURE(a);
      CHECK(row_of(m, s, a) == expected_rows[s][a]);
      CHECK(m.reward[m.row(s, a)] == expected_reward[s][a]);
    }
}

TEST_CASE("format: integers are indices, strings are names") {
  const json doc = json::parse(R"({
    "format": "fa-mdp/1", "discount": 0.5, "states": ["1", "0"],
    "factors": [{"values": ["1", "0"]}],
    "transitions": [
      {"state": "1", "action": ["1"], "next": {"0": 1}, "reward": 10},
      {"state": 1, "action": [1], "next": {"1": 1}, "reward": 20},
      {"state": "*", "action": "*", "next": [{"state": 1, "prob": 1}], "reward": 30}
    ]})");
  const Model m = apsolve::model_from_json(doc, "names.json");
  // State "1" is index 0, value "1" is index 0, successor "0" is index 1.
  CHECK(row_of(m, 0, 0) == Row{{1, 1.0}});
  CHECK(m.reward[m.row(0, 0)] == 10);
  CHECK(row_of(m, 1, 1) == Row{{0, 1.0}});
  CHECK(m.reward[m.row(1, 1)] == 20);
  CHECK(row_of(m, 0, 1) == Row{{1, 1.0}});
  CHECK(m.reward[m.row(0, 1)] == 30);
  CHECK(m.reward[m.row(1, 0)] == 30);
  CHECK(m.factors[0].name == "a1");
  CHECK(m.factors[0].persistence == 1);
  CHECK(m.initial == std::vector<double>{1.0, 0.0});
}

TEST_CASE("format: counted states and values are named by their decimal index") {
  json doc = json::parse(R"({
    "format": "fa-mdp/1", "discount": 0, "states": 12, "factors": [{"values": 3}, {"values": 2}],
    "initial": {"11": 1},
    "transitions": [{"state": "10", "action": ["2", 1], "next": {"11": 1}},
                    {"state": "*", "action": "*", "next": {"0": 1}}]})");
  const Model m = apsolve::model_from_json(doc, "counted.json");
  CHECK(m.states[10] == "10");
  CHECK(m.factors[1].values == std::vector<std::string>{"0", "1"});
  CHECK(m.factors[1].name == "a2");
  CHECK(row_of(m, 10, 5) == Row{{11, 1.0}});
  CHECK(row_of(m, 10, 4) == Row{{0, 1.0}});
  CHECK(m.initial[11] == 1.0);
  doc["transitions"][0]["state"] = "010";
  CHECK_THROWS_WITH_AS(apsolve::model_from_json(doc, "counted.json"),
                       doctest::Contains("unknown state name \"010\" (the states are named \"0\" to \"11\")"),
                       apsolve::InputError);
}

TEST_CASE("format: JSON, CBOR and MessagePack give identical models") {
  TempDir dir;
  const Model original = random_model(1);
  const json doc = apsolve::model_to_json(original);
  std::vector<Model> loaded;
  for (const char* name : {"m.json", "m.cbor", "m.msgpack", "m.mpk", "M.CBOR"}) {
    apsolve::write_document(doc, dir.path / name);
    loaded.push_back(apsolve::load_model(dir.path / name));
  }
  CHECK(apsolve::read_document(dir.path / "m.cbor") == doc);
  CHECK(apsolve::read_document(dir.path / "m.msgpack") == doc);
  for (const Model& m : loaded) CHECK(ref::model_differences(m, original) == "");
}

TEST_CASE("format: write_model then load_model reproduces every array exactly") {
  TempDir dir;
  for (std::uint64_t seed : {2u, 3u, 4u}) {
    const Model original = random_model(seed);
    apsolve::write_model(original, dir.path / "round.json");
    const Model back = apsolve::load_model(dir.path / "round.json");
    CHECK(ref::model_differences(back, original) == "");
    CHECK(std::signbit(back.reward[0]) == std::signbit(original.reward[0]));
    // A second trip changes nothing either, in every encoding.
    apsolve::write_model(back, dir.path / "round.cbor");
    CHECK(ref::model_differences(apsolve::load_model(dir.path / "round.cbor"), original) == "");
    CHECK(ref::model_differences(apsolve::model_from_json(apsolve::model_to_json(original), "x"), original) == "");
  }
  const json doc = apsolve::model_to_json(random_model(5));
  CHECK(doc["format"] == "fa-mdp/1");
  CHECK(doc["transitions"].size() == 13 * 6);
  CHECK(doc["transitions"][7]["action"] == json::array({0, 1}));
  CHECK(doc["factors"][1]["persistence"] == 3);
}

TEST_CASE("format: doubles print in a form that parses back to the same bits") {
  std::mt19937_64 rng(42);
  int checked = 0;
  for (int i = 0; i < 200000; ++i) {
    const double d = std::bit_cast<double>(rng());
    if (!std::isfinite(d)) continue;
    const double back = json::parse(json(d).dump()).get<double>();
    if (std::bit_cast<std::uint64_t>(back) != std::bit_cast<std::uint64_t>(d)) {
      FAIL("double " << json(d).dump() << " does not round-trip");
    }
    ++checked;
  }
  CHECK(checked > 190000);
  CHECK(json::parse(json(-0.0).dump()).get<double>() == 0.0);
  CHECK(std::signbit(json::parse(json(-0.0).dump()).get<double>()));
}

TEST_CASE("format: one rule per pair loads in linear time with first-match intact") {
  constexpr std::uint32_t S = 50000;
  json doc = {{"format", "fa-mdp/1"}, {"discount", 0.9}, {"states", S},
              {"factors", json::parse(R"([{"values": 2}, {"values": 2}])")}};
  json rules = json::array();
  rules.push_back({{"state", "*"}, {"action", {0, 0}}, {"next", {{"0", 1}}}, {"reward", -1}});
  for (std::uint32_t s = S; s-- > 0;)
    for (std::uint32_t a = 4; a-- > 0;)
      rules.push_back({{"state", s},
                       {"action", {a / 2, a % 2}},
                       {"next", {{std::to_string((s + 1) % S), 1}}},
                       {"reward", s + a}});
  doc["transitions"] = std::move(rules);
  const auto start = std::chrono::steady_clock::now();
  const Model m = apsolve::model_from_json(doc, "big.json");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  MESSAGE("loaded 200000 rules in " << seconds << " s");
  CHECK(seconds < 10.0);
  CHECK(m.transitions.nnz() == 4ull * S);
  CHECK(m.reward[m.row(7, 0)] == -1);
  CHECK(row_of(m, 7, 0) == Row{{0, 1.0}});
  CHECK(m.reward[m.row(7, 3)] == 10);
  CHECK(row_of(m, S - 1, 2) == Row{{0, 1.0}});
  CHECK(row_of(m, 7, 2) == Row{{8, 1.0}});
}
