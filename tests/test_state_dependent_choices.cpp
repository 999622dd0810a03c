// State-dependent choices (contract, rule "next": null): the availability mask read and
// written by fa-mdp/1 and PRISM's .tra, and the persistence rule under it — candidates are the
// available actions that keep the held values, and where none does the hold is released — in
// AP-PI, AP-VI and evaluation, against hand-derived values and the mask-aware references of
// tests/reference (value iteration on the augmented MDP, a dense solve of the policy's chain).
#include <cmath>
#include <cstring>
#include <iterator>
#include <fstream>
#include <string>

#include <doctest/doctest.h>

#include "apsolve/errors.hpp"
#include "apsolve/explicit.hpp"
#include "apsolve/format.hpp"
#include "apsolve/model_sink.hpp"
#include "apsolve/request.hpp"
#include "apsolve/solvers.hpp"
#include "reference.hpp"
#include "solver_configs.hpp"
#include "test_support.hpp"

using namespace apsolve;
using nlohmann::json;

namespace {

// s0: x=0 stays (reward 0), x=1 goes to s1 (reward 1); s1 offers only x=0, back to s0. With
// c = 2 the controller at phase 1 in s1 holds x=1, which s1 does not offer: the hold is
// released and x=0 runs. V(s0) = 1 + 0.81 V(s0) = 1 / 0.19, V(s1) = 0.81 V(s0).
const char* kRelease = R"({
  "format": "fa-mdp/1", "name": "release", "discount": 0.9, "states": ["s0", "s1"],
  "factors": [{"name": "x", "values": 2, "persistence": 2}],
  "transitions": [
    {"state": "s1", "action": [1], "next": null},
    {"state": "s0", "action": [1], "next": {"s1": 1}, "reward": 1},
    {"state": "*", "action": "*", "next": {"s0": 1}}
  ]})";

std::string refusal(const json& doc) {
  try {
    (void)model_from_json(doc, "m.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(loaded)";
}

}  // namespace

TEST_CASE("masks: \"next\": null reads into the mask, writes back, and round trips every bit") {
  const Model m = model_from_json(json::parse(kRelease), "release.json");
  REQUIRE(m.has_mask());
  CHECK(m.available == std::vector<bool>{true, true, true, false});
  CHECK(m.transitions.row_length(3) == 0);
  CHECK(m.reward[3] == 0.0);
  const json out = model_to_json(m);
  CHECK(out["transitions"][3]["next"].is_null());
  CHECK_FALSE(out["transitions"][3].contains("reward"));
  CHECK(ref::model_differences(model_from_json(out, "back.json"), m) == "");
  support::TempDir dir("masks");
  for (const char* name : {"m.json", "m.cbor", "m.msgpack"}) {
    CAPTURE(name);
    write_model(m, dir.path / name);
    CHECK(ref::model_differences(load_model(dir.path / name), m) == "");
  }
  // A model whose null rules match no pair first has no mask at all.
  json doc = json::parse(kRelease);
  doc["transitions"].insert(doc["transitions"].begin(), json::parse(R"({"state": "*", "action": "*", "next": {"s0": 1}})"));
  CHECK_FALSE(model_from_json(doc, "m.json").has_mask());
}

TEST_CASE("masks: the binary container writes version 2 with the mask, version 1 without, and reads both") {
  const Model m = ref::with_random_mask(ref::random_model(70, {2, 3}, {2, 3}, 3, 0.9, 41), 0.5, 42);  // 420 rows: 7 words
  const std::string bytes = binary_model_bytes(m);
  std::uint32_t version = 0, sections = 0;
  std::memcpy(&version, bytes.data() + 12, 4);
  std::memcpy(&sections, bytes.data() + 24, 4);
  CHECK(version == 2);
  CHECK(sections == 8);
  CHECK(ref::model_differences(binary_model_from_bytes(bytes, "m.fab"), m) == "");
  const Model plain = ref::random_model(6, {2, 2}, {2, 3}, 2, 0.9, 43);
  const std::string v1 = binary_model_bytes(plain);
  std::memcpy(&version, v1.data() + 12, 4);
  CHECK(version == 1);
  CHECK(ref::model_differences(binary_model_from_bytes(v1, "p.fab"), plain) == "");
  // The streaming writer (a regular file, header last) gives the same bytes.
  support::TempDir dir("masks-fab");
  auto sink = model_writer(dir.path / "m.fab", model_size(m));
  emit_model(m, *sink);
  std::ifstream in(dir.path / "m.fab", std::ios::binary);
  CHECK(std::string(std::istreambuf_iterator<char>(in), {}) == bytes);
  // A range of states carries its rows' mask.
  BinaryModelFile file(bytes, "m.fab");
  const ModelRows rows = file.read_rows(10, 5);
  REQUIRE(rows.available.size() == 5 * 6);
  for (std::uint64_t r = 0; r < rows.available.size(); ++r) CHECK(rows.available[r] == m.available[60 + r]);
}

TEST_CASE("masks: a damaged mask section is refused with the state or the row") {
  Model m = model_from_json(json::parse(kRelease), "release.json");
  std::string bytes = binary_model_bytes(m);
  std::uint64_t offset = 0;
  std::memcpy(&offset, bytes.data() + 32 + 7 * 32 + 8, 8);  // table entry 8: the mask's offset
  const auto reseal = [](std::string& b, std::uint64_t at, std::uint64_t word) {
    std::memcpy(b.data() + at, &word, 8);
    const std::uint64_t sum = xxh64(b.data() + at, 8);
    std::memcpy(b.data() + 32 + 7 * 32 + 24, &sum, 8);
    const std::uint64_t head = xxh64(b.data(), 288);
    std::memcpy(b.data() + 288, &head, 8);
  };
  std::string no_action = bytes;
  reseal(no_action, offset, 0b0011);  // s1's rows 2 and 3 both unavailable
  const auto refusal_of = [](const std::string& b) {
    try {
      (void)binary_model_from_bytes(b, "m.fab");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(loaded)");
  };
  CHECK(refusal_of(no_action) == "m.fab: at /available/1: state 1 has no available joint action");
  std::string listed = bytes;
  reseal(listed, offset, 0b0101);  // row 1 (s0, x=1) made unavailable, but its row lists s1
  CHECK(refusal_of(listed) == "m.fab: at /rows/1: an unavailable pair's row must list no successor");
}

TEST_CASE("masks: a state without an available action and a null rule with a reward are refused") {
  json doc = json::parse(kRelease);
  doc["transitions"][0]["action"] = "*";
  CHECK(refusal(doc).find("m.json: at /transitions/0: state \"s1\" has no available joint action") == 0);
  doc = json::parse(kRelease);
  doc["transitions"][0]["reward"] = 1.0;
  CHECK(refusal(doc).find("at /transitions/0/reward: a rule with \"next\": null") != std::string::npos);
}

TEST_CASE("masks: the released hold gives the hand-derived values in every solver configuration") {
  const Model m = model_from_json(json::parse(kRelease), "release.json");
  const double v0 = 1.0 / 0.19, v1 = 0.81 / 0.19;
  const std::vector<double> expect = ref::augmented_optimum(m);
  CHECK(expect[0] == doctest::Approx(v0).epsilon(1e-12));
  CHECK(expect[1] == doctest::Approx(v1).epsilon(1e-12));
  for (const auto& cfg : ref::all_configs()) {
    CAPTURE(cfg.name);
    const SolveResult r = ref::run(cfg, m, 1e-10);
    REQUIRE(r.outcome.converged());
    CHECK(std::abs(r.values[0] - v0) <= r.outcome.error_bound + 1e-12);
    CHECK(std::abs(r.values[1] - v1) <= r.outcome.error_bound + 1e-12);
    // Phase 1 in s1 with x = 1 held: the released entry runs x = 0, the only one available.
    CHECK(r.policy.actions[1][1 * 2 + 1] == 0);
  }
}

TEST_CASE("masks: random masked models agree with the mask-aware augmented optimum and chain") {
  const std::vector<ref::MaskedShape> shapes{
      {5, {3}, {3}, 2, 0.9, 0.5},             // one factor: every hold of an unavailable value releases
      {6, {2, 2}, {2, 3}, 2, 0.95, 0.4},      // coprime
      {5, {3, 2}, {2, 4}, 3, 0.9, 0.6},       // non-coprime, many releases
      {4, {2, 2, 2}, {1, 2, 4}, 2, 0.8, 0.3}, // three factors, nested
  };
  std::uint64_t seed = 500;
  for (const ref::MaskedShape& sh : shapes) {
    const Model m = ref::masked_random_model(sh, seed);
    ++seed;
    REQUIRE(m.has_mask());
    const ref::Digits d(m);
    const std::vector<double> expect = ref::augmented_optimum(m);
    for (const auto& cfg : ref::all_configs()) {
      CAPTURE(cfg.name);
      CAPTURE(seed);
      const SolveResult r = ref::run(cfg, m, 1e-9);
      REQUIRE(r.outcome.converged());
      for (std::uint32_t s = 0; s < m.num_states(); ++s)
        CHECK(std::abs(r.values[s] - expect[s]) <= r.outcome.error_bound + 1e-11 * (1 + std::abs(expect[s])));
      // Every entry is a candidate of the rule, checked by digits (not the library's schedule).
      for (std::uint32_t t = 0; t < d.L; ++t)
        for (std::uint32_t s = 0; s < m.num_states(); ++s)
          for (std::uint32_t prev = 0; prev < d.A; ++prev) {
            const std::uint32_t a = ref::proposal(r.policy, d, t, s, prev);
            CHECK(d.is_available(s, a));
            if (d.keeps(t, s, prev)) CHECK(d.project(t, prev, a) == a);
          }
      // The policy's value on its own chain (dense solve, the rule executed by digits).
      const auto chain = ref::chain_values(m, d, d.L, ref::deterministic_rule(r.policy, d));
      REQUIRE(chain);
      for (std::uint32_t s = 0; s < m.num_states(); ++s)
        CHECK(std::abs(chain->at(0, s, 0) - expect[s]) <= r.outcome.error_bound + chain->error + 1e-10);
      SolveOptions o;
      o.evaluation = Evaluation::direct;
      const EvaluationResult ev = evaluate_policy(m, r.policy, evaluation_options(o));
      CHECK(ev.objective == doctest::Approx(ref::dot_initial(m, expect)).epsilon(1e-7));
    }
    // A random pi^0 (Algorithm 1) is made available first and reaches the same optimum.
    SolveOptions o;
    o.limits.tolerance = 1e-9;
    o.initial_policy_seed = 3;
    const SolveResult r = solve_ap_pi(m, o);
    REQUIRE(r.outcome.converged());
    CHECK(r.objective == doctest::Approx(ref::dot_initial(m, expect)).epsilon(1e-8));
  }
}

TEST_CASE("masks: a policy that takes an unavailable pair or breaks a hold it could keep is refused") {
  const Model m = model_from_json(json::parse(kRelease), "release.json");
  SolveOptions o;
  const SolveResult r = solve_ap_pi(m, o);
  PeriodicPolicy bad = r.policy;
  bad.actions[0][1] = 1;  // phase 0, s1: x = 1 is not available
  CHECK_THROWS_WITH_AS(evaluate_policy(m, bad, evaluation_options(o)),
                       doctest::Contains("not available in state s1"), std::invalid_argument);
  bad = r.policy;
  bad.actions[1][0 * 2 + 0] = 1;  // phase 1, s0 holds x = 0, which s0 offers: the hold is kept
  CHECK_THROWS_WITH_AS(evaluate_policy(m, bad, evaluation_options(o)),
                       doctest::Contains("changes a factor that is not free"), std::invalid_argument);
}

TEST_CASE("masks: PRISM's .tra with fewer choices in some states reads into the mask") {
  support::TempDir dir("masks-tra");
  const auto path = dir.path / "m.tra";
  // State 0 has two choices, state 1 one, state 2 two (five choices, six transitions).
  std::ofstream(path) << "3 5 6\n0 0 1 1\n0 1 2 1\n1 0 0 0.5\n1 0 2 0.5\n2 0 2 1\n2 1 0 1\n";
  const Model m = load_explicit_model({path, {}, {}, {}, {}});
  CHECK(m.num_actions() == 2);
  CHECK(m.available == std::vector<bool>{true, true, true, false, true, true});
  CHECK(m.transitions.row_length(2) == 2);
  CHECK(m.transitions.row_length(3) == 0);
  m.check_consistency();
  std::ofstream(dir.path / "r.trew") << "3 5 1\n1 1 0 2\n";
  CHECK_THROWS_WITH_AS(load_explicit_model({path, {}, {}, dir.path / "r.trew", {}}),
                       doctest::Contains("state 1 has no choice 1 (it has 1)"), InputError);
}

TEST_CASE("masks: the front door answers a masked model with a baseline and AP-VI") {
  const Model m = model_from_json(json::parse(kRelease), "release.json");
  Request r;
  r.method = "naive";  // every baseline does (tests/test_masked_baselines.cpp)
  CHECK(solve(m, r).solution.objective == doctest::Approx(1.0 / 0.19).epsilon(1e-8));
  r.method = "ap-vi";
  CHECK(solve(m, r).solution.objective == doctest::Approx(1.0 / 0.19).epsilon(1e-8));
}
