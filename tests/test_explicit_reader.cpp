// PRISM's and Storm's explicit files (apsolve/explicit.hpp): the hand-written fixtures of
// tests/explicit in both dialects, their property values derived by hand (below), the
// round trip through fa-mdp/1, --persistence, and each malformed line refused with its place.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "apsolve/errors.hpp"
#include "apsolve/explicit.hpp"
#include "apsolve/format.hpp"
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

ExplicitFiles prism_choose() {
  return {kDir / "choose.tra", kDir / "choose.lab", kDir / "choose.srew", kDir / "choose.trew", kDir / "choose.sta"};
}
ExplicitFiles storm_choose() {
  const fs::path d = kDir / "storm";
  return {d / "choose.tra", d / "choose.lab", d / "choose.state.rew", d / "choose.trans.rew", {}};
}

std::vector<std::string> names(const Model& m) {
  std::vector<std::string> out;
  for (const auto& l : m.labels) out.push_back(l.name);
  return out;
}

// Writes `text` to dir/name and returns the path.
fs::path write(const fs::path& dir, const std::string& name, const std::string& text) {
  std::ofstream(dir / name) << text;
  return dir / name;
}


}  // namespace

// choose: s0 --a--> s1, s0 --b--> s2 (a trap); s1 --a--> s1 or s2 (1/2 each), s1 --b--> s3 (0.9,
// the goal) or s2 (0.1); s2, s3 absorbing; done = {s2, s3}. Rewards: state 0: 1, state 1: 2,
// transition (0, a, 1): 0.5, (1, b, 3): 10, so R = (1.5, 1 | 2, 11 | 0, 0 | 0, 0).
//   Pmax F goal = 0.9 (a, then b), Pmin = 0 (b). Rmax F done = 1.5 + 11 = 12.5, Rmin = 1 (b).
//   Persistence 3: a is held at s1 for phases 1 and 2 (s1 stays w.p. 1/4), then b is free:
//   Pmax = 0.25 * 0.9 = 0.225, Rmax = 1.5 + 2 + 0.5 * 2 + 0.25 * 11 = 7.25.
TEST_CASE("explicit: PRISM's files give the model, its labels, rewards and state names") {
  const Model m = apsolve::load_explicit_model(prism_choose());
  CHECK(m.num_states() == 4);
  CHECK(m.num_actions() == 2);
  REQUIRE(m.factors.size() == 1);
  CHECK(m.factors[0].values == std::vector<std::string>{"a", "b"});
  CHECK(m.reward == std::vector<double>{1.5, 1, 2, 11, 0, 0, 0, 0});
  CHECK(m.states == std::vector<std::string>{"(0)", "(1)", "(2)", "(3)"});
  CHECK(names(m) == std::vector<std::string>{"deadlock", "done", "goal", "init"});  // by name
  CHECK(m.labels[0].states.empty());
  CHECK(m.labels[1].states == std::vector<std::uint32_t>{2, 3});
  CHECK(m.labels[2].states == std::vector<std::uint32_t>{3});
  CHECK(m.labels[3].states == std::vector<std::uint32_t>{0});
  CHECK(m.initial == std::vector<double>{1, 0, 0, 0});
  CHECK_FALSE(m.has_discount);
  CHECK(m.transitions.nnz() == 10);
  CHECK(property(m, "Pmax=? [ F \"goal\" ]") == doctest::Approx(0.9).epsilon(1e-9));
  CHECK(property(m, "Pmin=? [ F \"goal\" ]") == doctest::Approx(0.0).epsilon(1e-9));
  CHECK(property(m, "Rmax=? [ F \"done\" ]") == doctest::Approx(12.5).epsilon(1e-9));
  CHECK(property(m, "Rmin=? [ F \"done\" ]") == doctest::Approx(1.0).epsilon(1e-9));
}

TEST_CASE("explicit: --persistence 3 on a PRISM model holds the choice for three steps") {
  Model m = apsolve::load_explicit_model(prism_choose());
  const std::vector<std::uint32_t> c{3};
  apsolve::set_persistence(m, c);
  CHECK(m.period() == 3);
  CHECK(property(m, "Pmax=? [ F \"goal\" ]") == doctest::Approx(0.225).epsilon(1e-9));
  CHECK(property(m, "Rmax=? [ F \"done\" ]") == doctest::Approx(7.25).epsilon(1e-9));
  const std::vector<std::uint32_t> two{3, 1}, zero{0};
  CHECK_THROWS_AS(apsolve::set_persistence(m, two), std::invalid_argument);
  CHECK_THROWS_AS(apsolve::set_persistence(m, zero), std::invalid_argument);
}

TEST_CASE("explicit: Storm's dialect reads to the same model, its choices named by index") {
  const Model p = apsolve::load_explicit_model(prism_choose());
  const Model s = apsolve::load_explicit_model(storm_choose());
  CHECK(s.factors[0].values == std::vector<std::string>{"0", "1"});
  CHECK(s.transitions.column() == p.transitions.column());
  CHECK(s.transitions.value() == p.transitions.value());
  CHECK(s.transitions.row_start() == p.transitions.row_start());
  CHECK(s.reward == p.reward);
  CHECK(names(s) == names(p));
  for (std::size_t k = 0; k < s.labels.size(); ++k) CHECK(s.labels[k].states == p.labels[k].states);
  CHECK(property(s, "Pmax=? [ F \"goal\" ]") == doctest::Approx(0.9).epsilon(1e-9));
}

// walk: s0 -> s1, s2 (1/2 each), s1 -> s0, s3 (1/2 each); P(F s3) from s0: x0 = x1 / 2,
// x1 = x0 / 2 + 1/2, so x0 = 1/3.
TEST_CASE("explicit: Markov chains in both dialects") {
  for (const fs::path& dir : {kDir, kDir / "storm"}) {
    INFO(dir.string());
    const Model m = apsolve::load_explicit_model({dir / "walk.tra", dir / "walk.lab", {}, {}, {}});
    CHECK(m.num_actions() == 1);
    CHECK(m.num_states() == 4);
    CHECK(property(m, "Pmax=? [ F \"goal\" ]") == doctest::Approx(1.0 / 3).epsilon(1e-9));
  }
}

TEST_CASE("explicit: an init label with no state names state 0, the initial state, and writes back") {
  support::TempDir dir("explicit-empty-init");
  const fs::path tra = write(dir.path, "m.tra", "2 2 2\n0 0 1 1\n1 0 1 1\n");
  const fs::path lab = write(dir.path, "m.lab", "0=\"init\" 1=\"deadlock\"\n1: 1\n");
  const Model m = apsolve::load_explicit_model({tra, lab, {}, {}, {}});
  CHECK(m.initial == std::vector<double>{1, 0});
  const auto init = std::find_if(m.labels.begin(), m.labels.end(), [](const auto& l) { return l.name == "init"; });
  REQUIRE(init != m.labels.end());
  CHECK(init->states == std::vector<std::uint32_t>{0});
  apsolve::write_explicit_model(m, dir.path / "w.tra", apsolve::ExplicitDialect::prism);
  CHECK(apsolve::load_explicit_model({dir.path / "w.tra", dir.path / "w.lab", {}, {}, {}}).initial == m.initial);
}

TEST_CASE("explicit: gzip-compressed files read as the plain ones (where the build has zlib)") {
  if (!apsolve::explicit_gzip_supported()) {
    CHECK(refusal({kDir / "walk.tra.gz", {}, {}, {}, {}}).find("configured without zlib") != std::string::npos);
    return;
  }
  const Model plain = apsolve::load_explicit_model({kDir / "walk.tra", kDir / "walk.lab", {}, {}, {}});
  const Model gz = apsolve::load_explicit_model({kDir / "walk.tra.gz", kDir / "walk.lab.gz", {}, {}, {}});
  CHECK(gz.name == "walk");
  CHECK(gz.transitions.column() == plain.transitions.column());
  CHECK(gz.transitions.value() == plain.transitions.value());
  REQUIRE(gz.labels.size() == plain.labels.size());
  CHECK(gz.labels[0].states == plain.labels[0].states);
  CHECK(apsolve::is_explicit_transitions("m.tra.gz"));
  CHECK_FALSE(apsolve::is_explicit_transitions("m.json.gz"));
  // Cut after 30 bytes: the stream ends inside the deflate data.
  const std::string cut = refusal({kDir / "truncated.tra.gz", {}, {}, {}, {}});
  INFO(cut);
  CHECK(cut.find("truncated.tra.gz: at line") != std::string::npos);
}

TEST_CASE("explicit: fa-mdp/1 and back gives the identical model") {
  const Model m = apsolve::load_explicit_model(prism_choose());
  support::TempDir dir("explicit-roundtrip");
  apsolve::write_model(m, dir.path / "choose.json");
  const Model b = apsolve::load_model(dir.path / "choose.json");
  CHECK(b.states == m.states);
  CHECK(b.factors[0].values == m.factors[0].values);
  CHECK(b.transitions.column() == m.transitions.column());
  CHECK(b.transitions.value() == m.transitions.value());
  CHECK(b.reward == m.reward);
  CHECK(b.initial == m.initial);
  CHECK(b.has_discount == m.has_discount);
  REQUIRE(b.labels.size() == m.labels.size());
  for (std::size_t k = 0; k < b.labels.size(); ++k) {
    CHECK(b.labels[k].name == m.labels[k].name);
    CHECK(b.labels[k].states == m.labels[k].states);
  }
}

TEST_CASE("explicit: each malformed line is refused with the file, the line and the problem") {
  support::TempDir dir("explicit-bad");
  const auto tra = [&](const std::string& text) { return refusal({write(dir.path, "m.tra", text), {}, {}, {}, {}}); };
  const auto has = [](const std::string& what, const std::string& piece) {
    INFO(what);
    CHECK(what.find(piece) != std::string::npos);
  };
  // A state with fewer choices is not an error (tests/test_state_dependent_choices.cpp).
  CHECK(tra("2 5 5\n0 0 1 1\n0 1 0 1\n0 2 1 1\n1 0 1 1\n1 1 1 1\n") == "(loaded)");
  has(tra("2 4 5\n0 0 1 1\n0 1 0 1\n1 0 1 1\n1 1 1 1\n"), "at line 1: the header declares 4 choices and 5 transitions but the file lists 4 and 4");
  CHECK(tra("2 4 4\n0 0 1 1\n0 1 0 1\n1 0 1 1\n1 1 1 1\n") == "(loaded)");
  has(tra("2 2 3\n0 0 1 1\n1 0 1 1\n"), "at line 1: the header declares 2 choices and 3 transitions but the file lists 2 and 2");
  has(tra("2 4 4\n0 0 1 1\n0 2 0 1\n1 0 1 1\n1 1 1 1\n"), "at line 3: choice 2 of state 0 follows choice 0: choice 1 is missing");
  has(tra("2 2 2\n0 0 2 1\n1 0 1 1\n"), "at line 2:");
  has(tra("2 2 3\n0 0 1 0.5\n0 0 0 0.4\n1 0 1 1\n"), "at line 3: the probabilities of state 0 choice 0");
  has(tra("2 2 2\n0 0 1 nan\n1 0 1 1\n"), "at line 2:");
  has(tra("2 2 3\n0 0 1 -0.5\n0 0 0 1.5\n1 0 1 1\n"), "at line 2:");
  has(tra("dtmc\n0 1 1\n2 2 1\n"), "at line 3: state 1 has no choices");
  has(tra("dtmc\n0 1 1\n0 1 0.5\n1 1 1\n"), "lists the transition to state 1 twice");
  {  // 2^20 entries past a 1 MiB memory limit: ResourceError while reading, not exhausted memory
    std::ofstream big(dir.path / "big.tra");
    big << "dtmc\n";
    for (int s = 0; s < (1 << 20) + 1; ++s) big << s << ' ' << s + 1 << " 1\n";
    big.close();
    apsolve::LoadOptions small;
    small.memory_limit = 1 << 20;
    CHECK_THROWS_AS(apsolve::load_explicit_model({dir.path / "big.tra", {}, {}, {}, {}}, small), apsolve::ResourceError);
  }
  CHECK(tra("dtmc\n0 1 1\n1 0 1\n") == "(loaded)");
  {  // finite rewards whose sum is not: the state's reward plus its transition's
    const fs::path t = write(dir.path, "o.tra", "dtmc\n0 0 1\n");
    const std::string why = refusal({t, {}, write(dir.path, "o.srew", "0 1e308\n"), write(dir.path, "o.trew", "0 0 1e308\n"), {}});
    CHECK(why.find("o.tra: at /: the reward of state 0 choice 0 sums to inf") != std::string::npos);
  }
  const fs::path good = write(dir.path, "g.tra", "dtmc\n0 1 1\n1 0 1\n");
  has(refusal({good, write(dir.path, "g.lab", "0=\"init\" 1=\"goal\"\n0: 0\n1: 2\n"), {}, {}, {}}),
      "g.lab: at line 3: the label id 2 was never declared");
  has(refusal({good, write(dir.path, "s.lab", "#DECLARATION\ninit\n#END\n1 goal\n"), {}, {}, {}}),
      "s.lab: at line 4: the label \"goal\" was never declared");
  has(refusal({good, {}, write(dir.path, "g.rew", "0 -1\n"), {}, {}}), "g.rew: at line 1: the reward -1 is negative");
  has(refusal({good, {}, {}, write(dir.path, "g.trew", "0 0 2\n"), {}}),
      "g.trew: at line 1: a reward for a transition that does not exist: state 0 choice 0 has no transition to state 0");
  has(refusal({good, {}, {}, {}, write(dir.path, "g.sta", "(x)\n0:(0)\n")}), "g.sta: at line 2: state 1 has no name");
}
