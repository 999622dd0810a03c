// save_solution streams ap-solution/1: the same bytes as the tree written by write_document, in
// JSON, CBOR and MessagePack, for every layout case (one-line and per-member containers, long
// rows, escaped names, "inf"), every shipped model and generator, every double back bit for
// bit, and the output rules of OutputFile (an interrupted write leaves the target as it was).
#include <algorithm>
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
#include "apsolve/explicit.hpp"
#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/request.hpp"
#include "format/binary_encoding.hpp"
#include "property_support.hpp"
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

// save_solution's file against write_document's of the whole tree, in every encoding.
void same_bytes(const Solution& sol, const Model& m, const std::string& what) {
  const support::TempDir scratch("solwriter");
  for (const char* ext : {".json", ".cbor", ".msgpack", ".mpk"}) {
    const fs::path streamed = scratch.path / (std::string("streamed") + ext), tree = scratch.path / (std::string("tree") + ext);
    apsolve::save_solution(sol, m, streamed);
    apsolve::write_document(apsolve::solution_to_json(sol, m), tree);
    const std::string a = bytes_of(streamed), b = bytes_of(tree);
    CHECK_MESSAGE(a.size() == b.size(), what, ext);
    CHECK_MESSAGE(a == b, what, ext);
    const Solution back = apsolve::load_solution(streamed, m);
    CHECK(back.policy.actions == sol.policy.actions);
    CHECK(back.step_policy.has_value() == sol.step_policy.has_value());
    if (back.step_policy && sol.step_policy) CHECK(back.step_policy->actions == sol.step_policy->actions);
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

TEST_CASE("solution writer: every shipped model and generator, discounted and per-step, in every encoding") {
  std::vector<Model> models;
  for (const auto& e : fs::directory_iterator(fs::path(APSOLVE_SOURCE_DIR) / "models"))
    if (e.path().extension() == ".json") models.push_back(apsolve::load_model(e.path()));
  const fs::path prism = fs::path(APSOLVE_SOURCE_DIR) / "models" / "prism";
  models.push_back(apsolve::load_explicit_model({prism / "choose.tra", prism / "choose.lab", {}, {}, {}}));
  models.push_back(apsolve::make_figure1());
  models.push_back(apsolve::make_random({.states = 300, .sizes = {2, 3}, .persistence = {1, 2}, .seed = 3}));
  models.push_back(apsolve::make_traffic({.rows = 1, .cols = 2, .persistence = {2, 3}, .capacity = 2}));
  models.push_back(apsolve::make_portfolio({}));
  models.push_back(property_support::property_model(80, {2, 2}, {1, 3}, 3, 5));  // labels goal and safe
  REQUIRE(models.size() >= 9);
  int runs = 0;
  for (const Model& m : models) {
    INFO("model ", m.name, " with ", m.num_states(), " states");
    if (m.has_discount) same_bytes(solved(m), m, m.name + " discounted"), ++runs;
    same_bytes(solved(m, "Rmax=? [ C<=6 ]"), m, m.name + " C<=6"), ++runs;
    const bool goal = std::any_of(m.labels.begin(), m.labels.end(), [](const auto& l) { return l.name == "goal"; });
    if (!goal) continue;
    same_bytes(solved(m, "Pmax=? [ F<=5 \"goal\" ]"), m, m.name + " F<=5"), ++runs;
    same_bytes(solved(m, "Pmin=? [ F \"goal\" ]"), m, m.name + " F"), ++runs;
  }
  CHECK(runs >= 20);
}

TEST_CASE("solution writer: CBOR and MessagePack pieces are nlohmann's at every width boundary") {
  using apsolve::Encoding;
  namespace fd = apsolve::format_detail;
  for (const Encoding e : {Encoding::cbor, Encoding::msgpack}) {
    INFO((e == Encoding::cbor ? "CBOR" : "MessagePack"));
    for (const std::uint64_t v : {0ull, 1ull, 23ull, 24ull, 127ull, 128ull, 255ull, 256ull, 65535ull, 65536ull,
                                  4294967295ull, 4294967296ull, 18446744073709551615ull}) {
      std::string mine, theirs;
      fd::encode_unsigned(e, v, mine);
      fd::encode(e, json(v), theirs);
      CHECK_MESSAGE(mine == theirs, v);
    }
    for (const std::size_t n : {0u, 1u, 15u, 16u, 23u, 24u, 31u, 32u, 255u, 256u, 65535u, 65536u}) {
      const std::string text(n, 'x');
      std::string mine, theirs;
      fd::encode_string(e, text, mine);
      fd::encode(e, json(text), theirs);
      CHECK_MESSAGE(mine == theirs, "string of ", n);
      // Containers of n items: the head, then each item's encoding.
      json list = json::array(), object = json::object();
      std::string list_mine, object_mine;
      fd::container_head(e, false, n, list_mine);
      fd::container_head(e, true, n, object_mine);
      for (std::size_t i = 0; i < n; ++i) {
        list.push_back(nullptr), fd::encode(e, json(nullptr), list_mine);
        object[fmt::format("k{:06}", i)] = i;  // keys in sorted order
        fd::encode_string(e, fmt::format("k{:06}", i), object_mine), fd::encode_unsigned(e, i, object_mine);
      }
      std::string list_theirs, object_theirs;
      fd::encode(e, list, list_theirs), fd::encode(e, object, object_theirs);
      CHECK_MESSAGE(list_mine == list_theirs, "list of ", n);
      CHECK_MESSAGE(object_mine == object_theirs, "object of ", n);
    }
  }
  std::string out;
  CHECK_THROWS_AS(fd::container_head(Encoding::msgpack, false, 4294967296ull, out), std::runtime_error);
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

  // In every encoding: an interrupted write leaves the target as it was and no temporary; a
  // step policy that does not fit the model is refused before anything is written.
  Solution broken = sol;
  broken.step_policy->actions[2].pop_back();
  const Solution other = solved(m);
  for (const char* ext : {".json", ".cbor", ".msgpack"}) {
    INFO(ext);
    const fs::path target = scratch.path / (std::string("sol") + ext);
    if (!fs::exists(target)) apsolve::save_solution(sol, m, target);
    const std::string before = bytes_of(target);
    std::atomic<bool> stop{true};
    CHECK_THROWS_AS(apsolve::save_solution(other, m, target, {&stop}), apsolve::Interrupted);
    CHECK(bytes_of(target) == before);
    const fs::path never = scratch.path / (std::string("never") + ext);
    CHECK_THROWS_AS(apsolve::save_solution(broken, m, never), std::invalid_argument);
    CHECK(!fs::exists(never));
  }
  CHECK_THROWS_AS(apsolve::save_solution(sol, m, scratch.path / "never.fab"), std::runtime_error);
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(scratch.path)) files.push_back(e.path().filename().string());
  std::sort(files.begin(), files.end());
  CHECK(files == std::vector<std::string>{"sol.cbor", "sol.json", "sol.msgpack"});  // no temporary left
}
