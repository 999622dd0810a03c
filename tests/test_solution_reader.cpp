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
      // Rows that are not lists of unsigned integers leave the parser's row path for the tree.
      {"an action negative", [](json& d) { d["policy"]["phases"][1]["actions"][1][1] = -1; }},
      {"an action a fraction", [](json& d) { d["policy"]["phases"][3]["actions"][2][0] = 1.5; }},
      {"an action a string", [](json& d) { d["policy"]["phases"][0]["actions"][3][0] = "0"; }},
      {"an action a list", [](json& d) { d["policy"]["phases"][5]["actions"][0][2] = json::array({0}); }},
      {"a row long", [](json& d) { d["policy"]["phases"][2]["actions"][1].push_back(0); }},
      {"a step action negative", [](json& d) { d["step_policy"]["steps"][1]["actions"][4][0] = -3; }},
      {"a step action null", [](json& d) { d["step_policy"]["steps"][2]["actions"][3][1] = nullptr; }},
      {"a step's held factor changed", [](json& d) {
         auto& row = d["step_policy"]["steps"][1]["actions"][0];
         row[0] = row[1];
       }},
      {"a state name a list of numbers", [](json& d) { d["state_order"][2] = json::array({1, 2}); }},
      {"a value a list of numbers", [](json& d) { d["values"][d["state_order"][0].get<std::string>()] = json::array({1}); }},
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

TEST_CASE("solution reader: a file cut off at any byte is refused as the tree's parser refuses it") {
  // Rows of 1, 2, 3 and 6 actions and a step policy; every prefix, in every encoding.
  const Model m = support::random_model(3, {2, 2, 3}, {1, 2, 3}, 5);
  const json doc = apsolve::solution_to_json(solved(m, "Rmax=? [ C<=2 ]"), m);
  const support::TempDir scratch("solreader");
  for (const char* ext : {".json", ".cbor", ".msgpack"}) {
    const fs::path whole = scratch.path / (std::string("whole") + ext), cut = scratch.path / (std::string("cut") + ext);
    apsolve::write_document(doc, whole);
    std::ifstream in(whole, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    int refused = 0;
    for (std::size_t n = 0; n < bytes.size(); ++n) {
      fs::remove(cut);  // a new file: rewriting one truncated makes ext4 flush it at close
      std::ofstream(cut, std::ios::binary) << bytes.substr(0, n);
      std::optional<InputError> tree, streamed;
      try {
        apsolve::solution_from_json(apsolve::read_document(cut), cut.string(), m);
      } catch (const InputError& e) {
        tree = e;
      }
      try {
        apsolve::load_solution(cut, m);
      } catch (const InputError& e) {
        streamed = e;
      }
      INFO(std::string(ext), " cut at ", n, " of ", bytes.size());
      REQUIRE(streamed.has_value() == tree.has_value());  // JSON without its final newline is whole
      if (!tree) continue;
      CHECK(streamed->pointer() == tree->pointer());
      CHECK(streamed->problem() == tree->problem());
      ++refused;
    }
    CHECK(refused + 1 >= static_cast<int>(bytes.size()));
    CHECK(refused > 300);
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

TEST_CASE("solution reader: a streamed row's bytes are dropped with it, so the limit bounds the tables") {
  // 21 tables of 20,000 rows: 1.7 MB of tables and 0.4 million rows in a 1.2 MB CBOR file. Each
  // row's own 24 bytes (its array) once stayed counted after it was dropped: 10 MB.
  const Model m = support::random_model(20000, {2}, {1}, 5);
  const Solution sol = solved(m, "Rmax=? [ C<=20 ]");
  REQUIRE(sol.step_policy.has_value());
  const support::TempDir scratch("solreader");
  const fs::path file = scratch.path / "rows.cbor";
  apsolve::save_solution(sol, m, file);
  REQUIRE(fs::file_size(file) < (2u << 20));
  const Solution back = apsolve::load_solution(file, m, {.memory_limit = 4u << 20});
  CHECK(back.step_policy->actions == sol.step_policy->actions);
  CHECK_THROWS_AS(apsolve::load_solution(file, m, {.memory_limit = 3u << 19}), apsolve::ResourceError);  // 1.5 MiB
}
