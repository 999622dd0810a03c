// Storm's DRN (apsolve/explicit.hpp): the hand-written fixtures tests/explicit/*.drn, the same
// models as their PRISM files (tests/test_explicit_reader.cpp derives the values), a reward
// model chosen by name, and each malformed line refused with its place.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "apsolve/errors.hpp"
#include "apsolve/explicit.hpp"
#include "apsolve/request.hpp"
#include "explicit_support.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using apsolve::ExplicitFiles;
using apsolve::Model;
using support::property;
using support::refusal;

const fs::path kDir = fs::path(APSOLVE_SOURCE_DIR) / "tests" / "explicit";

ExplicitFiles drn(const fs::path& path, std::string reward_model = {}) {
  ExplicitFiles f{path, {}, {}, {}, {}};
  f.reward_model = std::move(reward_model);
  return f;
}


const std::string kHead = "@type: MDP\n@parameters\n\n@reward_models\nr\n@nr_states\n2\n@nr_choices\n2\n@model\n";

}  // namespace

// choose.drn is choose.tra with its rewards as DRN writes them: "cost" has state rewards 1, 2
// and action rewards (0, a) 0.5, (1, b) 9 = 0.9 * 10, so R = (1.5, 1 | 2, 11 | 0, 0 | 0, 0) as
// from PRISM's .srew and .trew; "steps" is 1 per choice of s0 and s1: Rmin [F done] = 1 (b),
// Rmax = 1 + 2 (a at s1 leaves w.p. 1/2 a step).
TEST_CASE("DRN: an MDP with two reward models, labels and action names") {
  const Model p = apsolve::load_explicit_model(
      {kDir / "choose.tra", kDir / "choose.lab", kDir / "choose.srew", kDir / "choose.trew", {}});
  const Model m = apsolve::load_explicit_model(drn(kDir / "choose.drn", "cost"));
  CHECK(m.description == "DRN choose.drn");
  CHECK(m.factors[0].values == std::vector<std::string>{"a", "b"});
  CHECK(m.transitions.row_start() == p.transitions.row_start());
  CHECK(m.transitions.column() == p.transitions.column());
  CHECK(m.transitions.value() == p.transitions.value());
  CHECK(m.reward == p.reward);
  CHECK(m.initial == p.initial);
  REQUIRE(m.labels.size() == 3);  // done, goal, init (by name); PRISM's also has an empty deadlock
  CHECK(m.labels[0].name == "done");
  CHECK(m.labels[0].states == std::vector<std::uint32_t>{2, 3});
  CHECK(m.labels[1].name == "goal");
  CHECK(m.labels[1].states == std::vector<std::uint32_t>{3});
  CHECK(property(m, "Pmax=? [ F \"goal\" ]") == doctest::Approx(0.9).epsilon(1e-9));
  CHECK(property(m, "Rmax=? [ F \"done\" ]") == doctest::Approx(12.5).epsilon(1e-9));
  const Model steps = apsolve::load_explicit_model(drn(kDir / "choose.drn", "steps"));
  CHECK(steps.reward == std::vector<double>{1, 1, 1, 1, 0, 0, 0, 0});
  CHECK(property(steps, "Rmin=? [ F \"done\" ]") == doctest::Approx(1.0).epsilon(1e-9));
  CHECK(property(steps, "Rmax=? [ F \"done\" ]") == doctest::Approx(3.0).epsilon(1e-9));
  CHECK(refusal(drn(kDir / "choose.drn")).find("declares 2 reward models (cost, steps): choose one") != std::string::npos);
  CHECK(refusal(drn(kDir / "choose.drn", "time")).find("no reward model \"time\"") != std::string::npos);
}

TEST_CASE("DRN: a Markov chain, plain and gzip-compressed") {
  std::vector<fs::path> files{kDir / "walk.drn"};
  if (apsolve::explicit_gzip_supported()) files.push_back(kDir / "walk.drn.gz");
  for (const fs::path& f : files) {
    INFO(f.string());
    const Model m = apsolve::load_explicit_model(drn(f));
    CHECK(m.num_states() == 4);
    CHECK(m.num_actions() == 1);
    CHECK(m.reward == std::vector<double>(4, 0.0));
    CHECK(property(m, "Pmax=? [ F \"goal\" ]") == doctest::Approx(1.0 / 3).epsilon(1e-9));  // as walk.tra
  }
  CHECK(apsolve::is_explicit_transitions("m.drn"));
  CHECK(apsolve::is_explicit_transitions("m.drn.gz"));
  CHECK_FALSE(apsolve::is_explicit_transitions("m.json"));
}

TEST_CASE("DRN: each malformed line is refused with the file, the line and the problem") {
  support::TempDir dir("drn-bad");
  const auto load = [&](const std::string& text) {
    std::ofstream(dir.path / "m.drn") << text;
    return refusal(drn(dir.path / "m.drn"));
  };
  const auto has = [](const std::string& what, const std::string& piece) {
    INFO(what);
    CHECK(what.find(piece) != std::string::npos);
  };
  const std::string s0 = "state 0 [1]\n\taction a [0]\n\t\t1 : 1\n";
  const std::string s1 = "state 1 [0] goal\n\taction a [0]\n\t\t1 : 1\n";
  CHECK(load(kHead + s0 + s1) == "(loaded)");
  has(load(std::string(kHead).replace(0, 10, "@type: CTMC") + s0 + s1), "m.drn: at line 1: the model type CTMC is not supported");
  has(load("@type: MDP\n@parameters\np q\n@model\n"), "at line 3: parametric models are not supported");
  has(load("@type: MDP\n@parameters\n\n@nr_states\n2\n@placeholders\n"), "at line 6: placeholders");
  has(load("@type: MDP\n@parameters\n\n@model\n"), "at line 4: @model comes before @nr_states");
  has(load("@type: MDP\n@parameters\n\n@nr_states\n2\n@modl\n"), "at line 6: expected @type,");
  has(load(kHead + s0), "at line 7: @nr_states declares 2 states but the file lists 1");
  has(load(kHead + s0 + s1 + "state 2\n\taction a\n\t\t1 : 1\n"), "at line 17: state index 2 is out of range");
  has(load(kHead + s1), "at line 11: state 1 where state 0 comes next");
  has(load(kHead + "state 0 [1]\n\taction a [0]\n\t\t1 : 0.5\n\t\t0 : 0.4\n" + s1), "at line 14: the probabilities of state 0 choice 0");
  has(load(kHead + "state 0 [1]\n\taction a [0]\n\t\t1 : -1\n" + s1), "at line 13: a probability must not be negative");
  has(load(kHead + "state 0 [1]\n\taction a [0]\n\t\t1 : nan\n" + s1), "at line 13:");
  has(load(kHead + "state 0 [1]\n\taction a [0]\n\t\t2 : 1\n" + s1), "at line 13: state index 2 is out of range");
  has(load(kHead + "state 0 [1]\n\taction a [0]\n\t\t1 0.5\n" + s1), "at line 13: expected `target : probability`");
  has(load(kHead + "state 0 [1]\n\taction a [0]\n\t\t1 : 0.5\n\t\t1 : 0.5\n" + s1), "at line 14: state 0 choice 0 lists the transition to state 1 twice");
  has(load(kHead + "state 0 [-1]\n\taction a [0]\n\t\t1 : 1\n" + s1), "at line 11: the reward -1 is negative");
  has(load(kHead + "state 0 [1, 2]\n\taction a [0]\n\t\t1 : 1\n" + s1), "at line 11: 2 reward(s) where @reward_models declares 1");
  has(load(kHead + "state 0 [1]\n\t\t1 : 1\n" + s1), "at line 12: a transition before its state's first `action` line");
  // State 1 with fewer choices than state 0: its second action is not available (masks).
  CHECK(load(std::string(kHead).replace(kHead.find("2\n@model"), 1, "3") +
             "state 0 [1]\n\taction a [0]\n\t\t1 : 1\n\taction b [0]\n\t\t1 : 1\n" + s1) == "(loaded)");
  {
    const apsolve::Model m = apsolve::load_explicit_model(drn(dir.path / "m.drn"));
    CHECK(m.available == std::vector<bool>{true, true, true, false});
    CHECK(m.reward == std::vector<double>{1, 1, 0, 0});
  }
  has(load(kHead + "state 0 [1] 9lives\n\taction a [0]\n\t\t1 : 1\n" + s1), "at line 11: a label name must match");
  has(load(std::string(kHead).replace(kHead.find("2\n@model"), 1, "3") + s0 + s1),
      "at line 9: @nr_choices declares 3 choices but the file lists 2");
  has(load("@type: MDP\n@parameters\n\n"), "at line 3: the file ends before `@model`");
}
