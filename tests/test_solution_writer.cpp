// save_solution streams ap-solution/1: the same bytes as the tree written by write_document, for
// every layout case (one-line and per-member containers, long rows, escaped names, "inf"),
// every double back bit for bit, and the output rules of OutputFile (an interrupted write
// leaves the target as it was).
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <doctest/doctest.h>
#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/request.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using apsolve::Model;
using apsolve::Solution;
using nlohmann::json;

std::string bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// save_solution's file against write_document's of the whole tree, for JSON and CBOR.
void same_bytes(const Solution& sol, const Model& m, const std::string& what) {
  const support::TempDir scratch("solwriter");
  for (const char* ext : {".json", ".cbor"}) {
    const fs::path streamed = scratch.path / (std::string("streamed") + ext), tree = scratch.path / (std::string("tree") + ext);
    apsolve::save_solution(sol, m, streamed);
    apsolve::write_document(apsolve::solution_to_json(sol, m), tree);
    const std::string a = bytes_of(streamed), b = bytes_of(tree);
    CHECK_MESSAGE(a.size() == b.size(), what, ext);
    CHECK_MESSAGE(a == b, what, ext);
    CHECK(apsolve::load_solution(streamed, m).values.size() == m.num_states());
  }
}

Solution solved(const Model& m, const char* property = nullptr) {
  apsolve::Request request;
  if (property) request.property = property;
  return apsolve::solve(m, request).solution;
}

}  // namespace

TEST_CASE("solution writer: the streamed bytes are the tree's on every layout") {
  const Model fig = apsolve::make_figure1();
  same_bytes(solved(fig), fig, "figure1, tree-sized");
  same_bytes(solved(fig, "Rmax=? [ C<=8 ]"), fig, "figure1 step policy");
  // 120 states: values, state_order and every phase and step one member per line.
  const Model big = support::random_model(120, {2, 3}, {1, 2}, 7);
  same_bytes(solved(big), big, "120 states");
  same_bytes(solved(big, "Rmax=? [ C<=5 ]"), big, "120 states, step policy");
  // 20 states x 3 fixed parts: some phases just over the tree size, others under.
  const Model mid = support::random_model(20, {3, 2}, {2, 1}, 7);
  same_bytes(solved(mid, "Rmin=? [ C<=4 ]"), mid, "20 states");
  // 40 values held for 2 steps: a row of 40 actions is longer than its line.
  const Model wide = support::random_model(2, {40, 2}, {2, 1}, 7);
  same_bytes(solved(wide, "Rmax=? [ C<=3 ]"), wide, "rows over a line");
}

TEST_CASE("solution writer: escaped names, inf and awkward doubles come out as the tree has them") {
  json doc = {{"format", "fa-mdp/1"}, {"name", "odd \"names\""}, {"factors", {{{"name", "f\\1"}, {"values", 2}}}}};
  json states = json::array(), rules = json::array();
  for (int s = 0; s < 60; ++s) {
    const std::string name = s % 4 == 0 ? fmt::format("q\"{}", s) : s % 4 == 1 ? fmt::format("t\t{}", s)
                           : s % 4 == 2 ? fmt::format("stra\xc3\x9f" "e{}", s) : fmt::format("s{}", s);
    states.push_back(name);
    rules.push_back({{"state", name}, {"action", "*"}, {"next", {{name, 1.0}}}, {"reward", 1.0}});
  }
  doc["states"] = states, doc["transitions"] = rules, doc["discount"] = 0.5;
  const Model m = apsolve::model_from_json(doc, "odd.json");
  Solution sol = solved(m);
  const double odd[] = {HUGE_VAL, -0.0, 0.0, 4.9e-324, 2.2250738585072014e-308, 1e-5, 1e15, 1e16, 1e17,
                        0.1 + 0.2, 3.0, -1.5e300, 123456789012345678.0, 1.0 / 3.0};
  for (std::size_t s = 0; s < m.num_states(); ++s) sol.values[s] = odd[s % std::size(odd)];
  same_bytes(sol, m, "odd names and numbers");
}

TEST_CASE("solution writer: every double is read back bit for bit") {
  const Model m = support::random_model(3000, {2}, {1}, 7);
  Solution sol = solved(m);
  std::mt19937_64 rng(11);
  for (double& v : sol.values) {
    do v = std::bit_cast<double>(rng());
    while (!std::isfinite(v));
  }
  sol.values[0] = -0.0, sol.values[1] = 5e-324, sol.values[2] = std::numeric_limits<double>::max();
  const support::TempDir scratch("solwriter");
  apsolve::save_solution(sol, m, scratch.path / "bits.json");
  const Solution back = apsolve::load_solution(scratch.path / "bits.json", m);
  REQUIRE(back.values.size() == sol.values.size());
  std::size_t same = 0;
  for (std::size_t s = 0; s < sol.values.size(); ++s)
    same += std::bit_cast<std::uint64_t>(back.values[s]) == std::bit_cast<std::uint64_t>(sol.values[s]);
  CHECK(same == sol.values.size());
}

TEST_CASE("solution writer: a step policy comes back from the file, and an interrupted write changes nothing") {
  const Model m = support::random_model(200, {2, 2}, {1, 3}, 7);
  const Solution sol = solved(m, "Rmax=? [ C<=6 ]");
  REQUIRE(sol.step_policy.has_value());
  const support::TempDir scratch("solwriter");
  const fs::path out = scratch.path / "sol.json";
  apsolve::save_solution(sol, m, out);
  const Solution back = apsolve::load_solution(out, m);
  REQUIRE(back.step_policy.has_value());
  CHECK(back.step_policy->actions == sol.step_policy->actions);
  CHECK(back.policy.actions == sol.policy.actions);
  CHECK(!back.extra.contains("step_policy"));

  const std::string before = bytes_of(out);
  std::atomic<bool> stop{true};
  CHECK_THROWS_AS(apsolve::save_solution(solved(m), m, out, {&stop}), apsolve::Interrupted);
  CHECK(bytes_of(out) == before);
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(scratch.path)) ++files;
  CHECK(files == 1);  // no temporary left
  // A step policy that does not fit the model is refused before anything is written.
  Solution broken = sol;
  broken.step_policy->actions[2].pop_back();
  CHECK_THROWS_AS(apsolve::save_solution(broken, m, scratch.path / "never.json"), std::invalid_argument);
  CHECK(!fs::exists(scratch.path / "never.json"));
}
