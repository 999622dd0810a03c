// Writing PRISM's explicit files, Storm's dialect and DRN (apsolve/explicit.hpp): each model
// read back is the same model, every probability and reward the same double, and what the
// formats cannot hold is refused.
#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "apsolve/errors.hpp"
#include "apsolve/explicit.hpp"
#include "apsolve/format.hpp"
#include "reference.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using apsolve::ExplicitDialect;
using apsolve::Model;

const fs::path kSource = fs::path(APSOLVE_SOURCE_DIR);

// Writes `m` in `dialect` and reads it back with the companions the writer names.
Model round_trip(const Model& m, ExplicitDialect dialect, const fs::path& dir, bool chain = false) {
  const fs::path out = dir / (dialect == ExplicitDialect::drn ? "m.drn" : "m.tra");
  apsolve::write_explicit_model(m, out, dialect, chain);
  apsolve::ExplicitFiles files{out, {}, {}, {}, {}};
  for (const fs::path& f : apsolve::explicit_output_files(m, out, dialect, chain)) {
    const std::string name = f.filename().string();
    if (name == "m.lab") files.labels = f;
    else if (name == "m.trew" || name == "m.trans.rew") files.transition_rewards = f;
    else if (name == "m.srew" || name == "m.state.rew") files.state_rewards = f;
    else if (name == "m.sta") files.states = f;
    CHECK(fs::exists(f));
  }
  return apsolve::load_explicit_model(files);
}

// The same model up to what the formats do not carry: factors (one "action" factor of the
// joint actions), persistences and discount; "init" is added to the labels, and DRN has no
// label that no state carries.
void check_same(const Model& m, const Model& b, ExplicitDialect dialect) {
  CHECK(b.transitions.group_start() == m.transitions.group_start());
  CHECK(b.transitions.row_start() == m.transitions.row_start());
  CHECK(b.transitions.column() == m.transitions.column());
  CHECK(b.transitions.value() == m.transitions.value());  // bit for bit
  CHECK(b.reward == m.reward);
  CHECK(b.initial == m.initial);
  CHECK(b.available == m.available);
  REQUIRE(b.factors.size() == 1);
  for (std::uint32_t a = 0; a < m.num_actions(); ++a)
    CHECK(b.factors[0].values[a] == (dialect == ExplicitDialect::storm ? std::to_string(a)
                                     : m.factors.size() == 1 ? m.factors[0].values[a] : m.action_label(a)));
  if (dialect == ExplicitDialect::prism) CHECK(b.states == m.states);
  std::vector<apsolve::Label> expected = m.labels;
  if (std::none_of(expected.begin(), expected.end(), [](const auto& l) { return l.name == "init"; })) {
    apsolve::Label init{"init", {}};
    for (std::uint32_t s = 0; s < m.num_states(); ++s)
      if (m.initial[s] > 0) init.states.push_back(s);
    expected.push_back(init);
  }
  if (dialect == ExplicitDialect::drn)  // DRN names labels on the states only: an empty one is gone
    std::erase_if(expected, [](const auto& l) { return l.states.empty(); });
  std::sort(expected.begin(), expected.end(), [](const auto& x, const auto& y) { return x.name < y.name; });
  REQUIRE(b.labels.size() == expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k) {
    CHECK(b.labels[k].name == expected[k].name);
    CHECK(b.labels[k].states == expected[k].states);
  }
}

constexpr ExplicitDialect kDialects[] = {ExplicitDialect::prism, ExplicitDialect::storm, ExplicitDialect::drn};

}  // namespace

TEST_CASE("explicit writers: figure1 in each dialect reads back to the same model") {
  const Model m = apsolve::load_model(kSource / "models" / "figure1.json");
  support::TempDir dir("explicit-write");
  for (ExplicitDialect d : kDialects) {
    INFO(static_cast<int>(d));
    const Model b = round_trip(m, d, dir.path);
    check_same(m, b, d);
    CHECK_FALSE(b.has_discount);
  }
  const auto files = apsolve::explicit_output_files(m, dir.path / "m.tra", ExplicitDialect::prism);
  CHECK(files.size() == 4);  // .tra .lab .trew .sta (figure1 has a reward)
}

TEST_CASE("explicit writers: random models with non-round doubles, every bit preserved") {
  support::TempDir dir("explicit-write-random");
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    Model m = ref::random_model(7, {3, 2}, {1, 2}, 4, 0.9, seed);
    for (double& r : m.reward) r += 0.5;  // explicit rewards are not negative
    m.initial.assign(m.num_states(), 0.0);
    m.initial.front() = m.initial.back() = 0.5;
    m.labels = {{"goal", {2, 5}}, {"deadlock", {}}};
    for (ExplicitDialect d : kDialects) {
      INFO("seed ", seed, " dialect ", static_cast<int>(d));
      check_same(m, round_trip(m, d, dir.path), d);
    }
  }
}

TEST_CASE("explicit writers: state-dependent choices are a state's first choices, written and read back") {
  support::TempDir dir("explicit-write-masks");
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    Model m = ref::with_random_mask(ref::random_model(9, {4}, {1}, 3, 0.9, seed), 0.5, seed, true);
    for (double& r : m.reward) r = std::max(r, 0.0);
    m.initial.assign(m.num_states(), 0.0);
    m.initial[1] = 1.0;
    REQUIRE(m.has_mask());
    for (ExplicitDialect d : kDialects) {
      INFO("seed ", seed, " dialect ", static_cast<int>(d));
      check_same(m, round_trip(m, d, dir.path), d);
    }
  }
  // Another mask: each state's available rows become its choices 0 ... k-1 in order, a
  // faithful MDP whose choices are numbered anew.
  Model m = ref::with_random_mask(ref::random_model(9, {4}, {1}, 3, 0.9, 7), 0.5, 7);
  for (double& r : m.reward) r = std::max(r, 0.0);
  m.initial.assign(m.num_states(), 0.0);
  m.initial[0] = 1.0;
  const Model b = round_trip(m, ExplicitDialect::prism, dir.path);
  const std::uint32_t A = m.num_actions();
  REQUIRE(b.num_actions() <= A);
  for (std::uint32_t s = 0; s < m.num_states(); ++s) {
    std::uint32_t c = 0;
    for (std::uint32_t a = 0; a < A; ++a) {
      if (!m.is_available(m.row(s, a))) continue;
      INFO("state ", s, " action ", a, " choice ", c);
      REQUIRE(b.is_available(b.row(s, c)));
      CHECK(b.reward[b.row(s, c)] == m.reward[m.row(s, a)]);
      CHECK(b.transitions.row_length(b.row(s, c)) == m.transitions.row_length(m.row(s, a)));
      ++c;
    }
    for (; c < b.num_actions(); ++c) CHECK_FALSE(b.is_available(b.row(s, c)));
  }
}

TEST_CASE("explicit writers: Markov chains, and what the formats cannot hold") {
  support::TempDir dir("explicit-write-chain");
  Model m = ref::random_model(5, {1}, {1}, 3, 0.9, 11);
  for (double& r : m.reward) r += 0.5;
  m.initial.assign(m.num_states(), 0.0);
  m.initial[0] = 1.0;
  for (ExplicitDialect d : kDialects) {
    INFO(static_cast<int>(d));
    check_same(m, round_trip(m, d, dir.path, true), d);
  }
  Model negative = m;
  negative.reward[3] = -1;
  CHECK_THROWS_AS(apsolve::write_explicit_model(negative, dir.path / "n.tra", ExplicitDialect::prism), apsolve::InputError);
  Model skewed = m;
  skewed.initial[0] = 0.25;
  skewed.initial[1] = 0.75;
  CHECK_THROWS_AS(apsolve::write_explicit_model(skewed, dir.path / "n.drn", ExplicitDialect::drn), apsolve::InputError);
  CHECK_FALSE(fs::exists(dir.path / "n.tra"));
  CHECK_FALSE(fs::exists(dir.path / "n.drn"));
  CHECK(apsolve::explicit_dialect_for("x.drn", false) == ExplicitDialect::drn);
  CHECK(apsolve::explicit_dialect_for("x.tra", true) == ExplicitDialect::storm);
  CHECK_THROWS_AS(apsolve::explicit_dialect_for("x.json", false), std::invalid_argument);
}
