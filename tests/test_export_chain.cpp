// --export-chain (apsolve/analysis.hpp induced_chain, written by the explicit writers): the
// chain a returned policy induces, read back as a Markov chain from PRISM's files or DRN,
// gives the policy's value again through tests/reference's solvers, which know nothing of
// phases or persistence.
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "apsolve/analysis.hpp"
#include "apsolve/explicit.hpp"
#include "apsolve/format.hpp"
#include "apsolve/request.hpp"
#include "property_reference.hpp"
#include "reference.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using apsolve::ExplicitDialect;
using apsolve::Model;

const fs::path kSource = fs::path(APSOLVE_SOURCE_DIR);

// The chain of `policy` written in `dialect` and read back.
Model exported(const Model& m, const apsolve::PeriodicPolicy& policy, ExplicitDialect dialect, const fs::path& dir) {
  const fs::path out = dir / (dialect == ExplicitDialect::drn ? "c.drn" : "c.tra");
  const Model chain = apsolve::induced_chain(m, policy);
  apsolve::write_explicit_model(chain, out, dialect, true, {}, "phase,state,held");
  apsolve::ExplicitFiles files{out, {}, {}, {}, {}};
  if (dialect == ExplicitDialect::prism) {
    files.labels = dir / "c.lab";
    files.states = dir / "c.sta";
    if (fs::exists(dir / "c.srew")) files.state_rewards = dir / "c.srew";
  }
  Model back = apsolve::load_explicit_model(files);
  CHECK(back.num_actions() == 1);
  CHECK(back.num_states() == chain.num_states());
  return back;
}

std::vector<char> in_label(const Model& m, const std::string& name) {
  std::vector<char> v(m.num_states(), 0);
  for (const auto& l : m.labels)
    if (l.name == name)
      for (std::uint32_t s : l.states) v[s] = 1;
  return v;
}

apsolve::Answer check(const Model& m, const std::string& property) {
  apsolve::Request r;
  r.property = property;
  r.limits.tolerance = 1e-12;
  apsolve::Answer a = apsolve::solve(m, r);
  REQUIRE(a.property);
  return a;
}

}  // namespace

// choose with persistence 3 (tests/test_explicit_reader.cpp derives Pmax = 0.225, Rmax = 7.25).
TEST_CASE("export chain: a property's policy, rechecked on the chain read back") {
  Model m = apsolve::load_explicit_model({kSource / "tests/explicit/choose.tra", kSource / "tests/explicit/choose.lab",
                                          kSource / "tests/explicit/choose.srew", kSource / "tests/explicit/choose.trew", {}});
  const std::vector<std::uint32_t> c{3};
  apsolve::set_persistence(m, c);
  support::TempDir dir("export-chain");
  const apsolve::Answer p = check(m, "Pmax=? [ F \"goal\" ]");
  for (ExplicitDialect d : {ExplicitDialect::prism, ExplicitDialect::drn}) {
    INFO(static_cast<int>(d));
    const Model chain = exported(m, p.property->policy, d, dir.path);
    const std::vector<char> all(chain.num_states(), 1);
    const auto v = ref::reach_probability(chain, all, in_label(chain, "goal"), true).values;
    CHECK(ref::dot_initial(chain, v) == doctest::Approx(0.225).epsilon(1e-12));
    CHECK(ref::dot_initial(chain, v) == doctest::Approx(p.property->result).epsilon(1e-9));
    if (d == ExplicitDialect::prism) CHECK(chain.states[0] == "(0,0,0)");
  }
  const apsolve::Answer r = check(m, "Rmax=? [ F \"done\" ]");
  const Model chain = exported(m, r.property->policy, ExplicitDialect::prism, dir.path);
  const auto v = ref::reach_reward(chain, in_label(chain, "done"), true).values;
  CHECK(ref::dot_initial(chain, v) == doctest::Approx(7.25).epsilon(1e-12));
}

// figure1: the optimal 6-periodic policy's value gamma^6 / (1 - gamma) = 14.7018 (its model's
// description derives it) is the chain's discounted value at the initial node.
TEST_CASE("export chain: a discounted solve's policy, its value on the chain read back") {
  const Model m = apsolve::load_model(kSource / "models" / "figure1.json");
  apsolve::Request r;
  r.limits.tolerance = 1e-12;
  const apsolve::Answer a = apsolve::solve(m, r);
  support::TempDir dir("export-chain-discounted");
  for (ExplicitDialect d : {ExplicitDialect::prism, ExplicitDialect::drn}) {
    INFO(static_cast<int>(d));
    Model chain = exported(m, a.solution.policy, d, dir.path);
    chain.discount = m.discount;  // the explicit formats carry none
    chain.has_discount = true;
    const double value = ref::dot_initial(chain, ref::augmented_optimum(chain));
    CHECK(value == doctest::Approx(std::pow(0.95, 6) / 0.05).epsilon(1e-9));
    CHECK(value == doctest::Approx(a.solution.objective).epsilon(1e-9));
  }
}
