// load_solution streams ap-solution/1 (src/format/solution_io.cpp): it must give the Solution the
// tree gives (solution_from_json of the whole parsed document) for every encoding, and refuse a
// malformed file with the tree's message, file and JSON Pointer.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <string>

#include <doctest/doctest.h>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/request.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using apsolve::InputError;
using apsolve::Model;
using apsolve::Solution;
using nlohmann::json;

Solution solved(const Model& m, const char* property = nullptr) {
  apsolve::Request request;
  if (property) request.property = property;
  return apsolve::solve(m, request).solution;
}

void same_solution(const Solution& a, const Solution& b) {
  CHECK(a.model == b.model);
  CHECK(a.method == b.method);
  CHECK(a.discount == b.discount);
  CHECK(a.persistence == b.persistence);
  CHECK(a.period == b.period);
  CHECK(a.converged == b.converged);
  CHECK(a.objective == b.objective);
  CHECK(a.states == b.states);
  CHECK(a.values == b.values);
  CHECK(a.error_bound == b.error_bound);
  CHECK(a.policy.actions == b.policy.actions);
  CHECK(a.step_policy.has_value() == b.step_policy.has_value());
  if (a.step_policy && b.step_policy) CHECK(a.step_policy->actions == b.step_policy->actions);
  CHECK(a.seconds == b.seconds);
  CHECK(a.iterations == b.iterations);
  CHECK(a.extra == b.extra);
}

// The streamed read of `doc` written as `name` against the tree's read of the same document.
std::optional<InputError> streamed_error(const json& doc, const Model& m, const fs::path& file) {
  apsolve::write_document(doc, file);
  try {
    apsolve::load_solution(file, m);
  } catch (const InputError& e) {
    return e;
  }
  return std::nullopt;
}

std::optional<InputError> tree_error(const json& doc, const Model& m, const std::string& file) {
  try {
    apsolve::solution_from_json(doc, file, m);
  } catch (const InputError& e) {
    return e;
  }
  return std::nullopt;
}

}  // namespace

TEST_CASE("solution reader: the streamed read is the tree's on the shipped models, in every encoding") {
  const support::TempDir scratch("solreader");
  std::vector<fs::path> shipped;
  for (const auto& entry : fs::directory_iterator(fs::path(APSOLVE_SOURCE_DIR) / "models"))
    if (entry.path().extension() == ".json") shipped.push_back(entry.path());
  REQUIRE(shipped.size() >= 3);
  for (const fs::path& path : shipped) {
    const Model m = apsolve::load_model(path);
    std::vector<Solution> cases{solved(m)};
    cases.push_back(solved(m, "Rmax=? [ C<=5 ]"));  // with a step_policy
    for (const Solution& sol : cases) {
      for (const char* ext : {".json", ".cbor", ".msgpack"}) {
        const fs::path file = scratch.path / (path.stem().string() + ext);
        apsolve::save_solution(sol, m, file);
        const Solution streamed = apsolve::load_solution(file, m);
        const Solution tree = apsolve::solution_from_json(apsolve::read_document(file), file.string(), m);
        INFO(file.string());
        same_solution(streamed, tree);
        same_solution(streamed, apsolve::solution_from_json(apsolve::solution_to_json(sol, m), "x", m));
      }
    }
  }
}

TEST_CASE("solution reader: each malformed member is refused with the tree's message and pointer") {
  // L = 6 (persistence 1, 2, 3): phases with 1, 2, 3 and 6 fixed parts; a 4-step step policy.
  const Model m = support::random_model(5, {2, 2, 3}, {1, 2, 3}, 5);
  const json good = apsolve::solution_to_json(solved(m, "Rmax=? [ C<=4 ]"), m);
  REQUIRE(good.contains("step_policy"));
  const std::vector<std::pair<const char*, std::function<void(json&)>>> edits{
      {"a value not a number", [](json& d) { d["values"][d["state_order"][1].get<std::string>()] = "1"; }},
      {"an unknown state", [](json& d) { d["values"]["zz"] = 1.0; }},
      {"a missing value", [](json& d) { d["values"].erase(d["state_order"][3].get<std::string>()); }},
      {"state_order out of order", [](json& d) { std::swap(d["state_order"][0], d["state_order"][1]); }},
      {"state_order short", [](json& d) { d["state_order"].erase(4); }},
      {"a row short", [](json& d) { d["policy"]["phases"][1]["actions"][2].erase(0); }},
      {"rows short", [](json& d) { d["policy"]["phases"][1]["actions"].erase(0); }},
      {"rows long", [](json& d) { d["policy"]["phases"][3]["actions"].push_back(json::array({0})); }},
      {"an action out of range", [](json& d) { d["policy"]["phases"][0]["actions"][4][0] = 99; }},
      {"an action not a list", [](json& d) { d["policy"]["phases"][2]["actions"][0] = 1; }},
      {"a held factor changed", [](json& d) {
         auto& row = d["policy"]["phases"][1]["actions"][0];
         row[0] = row[1];
       }},
      {"a step row short", [](json& d) { d["step_policy"]["steps"][2]["actions"][0] = json::array(); }},
      {"a step action out of range", [](json& d) { d["step_policy"]["steps"][3]["actions"][1][0] = 1000; }},
      {"a step's rows short", [](json& d) { d["step_policy"]["steps"][1]["actions"].erase(0); }},
      {"a step's phase", [](json& d) { d["step_policy"]["steps"][1]["phase"] = 5; }},
      // Two problems: the head's is the one the tree reports first, wherever the rows stand.
      {"the period and a row", [](json& d) {
         d["period"] = 2;
         d["policy"]["phases"][0]["actions"][0] = json::array();
       }},
      {"a value and a row", [](json& d) {
         d["values"]["zz"] = 1.0;
         d["policy"]["phases"][0]["actions"][0] = json::array();
       }},
  };
  const support::TempDir scratch("solreader");
  for (const auto& [what, edit] : edits) {
    json doc = good;
    edit(doc);
    for (const char* ext : {".json", ".cbor", ".msgpack"}) {
      const fs::path file = scratch.path / (std::string("bad") + ext);
      const auto tree = tree_error(doc, m, file.string());
      const auto streamed = streamed_error(doc, m, file);
      INFO(what, " ", ext);
      REQUIRE(tree.has_value());
      REQUIRE(streamed.has_value());
      CHECK(std::string(streamed->what()) == std::string(tree->what()));
      CHECK(streamed->file() == file.string());
      CHECK(streamed->pointer() == tree->pointer());
    }
  }
}

TEST_CASE("solution reader: a repeated state and a cut-off file are refused where they are") {
  const Model m = support::random_model(4, {3}, {2}, 5);
  const Solution sol = solved(m);
  const support::TempDir scratch("solreader");
  const fs::path file = scratch.path / "sol.json";
  apsolve::save_solution(sol, m, file);
  std::ifstream in(file, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();

  // A value given twice: the tree's parser refuses the key; the streamed object checks it.
  const std::string first = "\"" + m.states[0] + "\":";  // a one-line container: dump()'s layout
  const auto at = text.find(first, text.find("\"values\""));
  REQUIRE(at != std::string::npos);
  std::string twice = text;
  twice.insert(at, first + "1.5,");
  std::ofstream(file, std::ios::binary) << twice;
  try {
    apsolve::load_solution(file, m);
    FAIL("a repeated value was accepted");
  } catch (const InputError& e) {
    CHECK(e.pointer() == "/values/" + m.states[0]);
    CHECK(e.problem() == "duplicate key \"" + m.states[0] + "\" (each key may appear once per object)");
  }

  // Cut after the first row of the second phase: the parser's message, at the row it stopped in.
  const auto phases = text.find("\"phases\"");
  REQUIRE(phases != std::string::npos);
  const auto actions1 = text.find("\"actions\"", text.find("\"actions\"", phases) + 1);
  REQUIRE(actions1 != std::string::npos);
  const auto row0_end = text.find("]", actions1);
  std::ofstream(file, std::ios::binary | std::ios::trunc) << text.substr(0, row0_end + 1);
  try {
    apsolve::load_solution(file, m);
    FAIL("a cut-off file was accepted");
  } catch (const InputError& e) {
    CHECK(e.file() == file.string());
    CHECK(e.pointer() == "/policy/phases/1/actions/1");
    CHECK(e.problem().find("syntax error") != std::string::npos);
  }
}
