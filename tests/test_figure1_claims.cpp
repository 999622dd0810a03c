// Section 3's claims on the Figure-1 counterexample, with exact values:
// (i) a non-stationary c-persistent policy reaches s3 (AP-PI finds value gamma^6/(1-gamma));
// (ii) every c-persistent policy induced by a stationary deterministic policy is strictly
// worse (all 256 enumerated; each has value 0), and the naive one loops s0 <-> s1.
#include <doctest/doctest.h>

#include <cmath>
#include <set>

#include "apsolve/analysis.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/solvers.hpp"
#include "reference.hpp"
#include "solver_configs.hpp"

using namespace apsolve;

namespace {
const std::vector<std::uint32_t> kSizes{2, 2}, kPersistence{2, 3};

std::uint32_t successor(const Model& m, std::uint32_t s, std::uint32_t a) {
  const auto r = m.row(s, a);
  REQUIRE(m.transitions.row_start()[r + 1] - m.transitions.row_start()[r] == 1);
  return m.transitions.column()[m.transitions.row_start()[r]];
}

// Deterministic rollout of a stationary pi under persistence, with Eq. 4 written out.
double rollout_stationary(const Model& m, const std::vector<std::uint32_t>& pi,
                          std::set<std::uint32_t>* visited = nullptr) {
  std::uint32_t s = 0, prev = 0;
  double value = 0, disc = 1;
  for (std::uint32_t t = 0; t < 1500; ++t) {
    const std::uint32_t a = ref::gamma_proj(t, prev, pi[s], kSizes, kPersistence);
    if (visited) visited->insert(s);
    value += disc * m.reward[m.row(s, a)];
    disc *= m.discount;
    s = successor(m, s, a);
    prev = a;
  }
  return value;
}
}  // namespace

TEST_CASE("Figure 1 (i): AP-PI's non-stationary policy reaches s3 with value gamma^6/(1-gamma)") {
  const Model m = make_figure1();
  REQUIRE(m.period() == 6);
  const double g = m.discount, optimum = std::pow(g, 6) / (1 - g);
  for (const auto& cfg : ref::all_configs()) {
    CAPTURE(cfg.name);
    const SolveResult r = ref::run(cfg, m, 1e-10);
    CHECK(r.outcome.converged());
    CHECK(r.objective == doctest::Approx(optimum).epsilon(1e-10));
    CHECK(std::abs(r.objective - optimum) <= r.outcome.error_bound + 1e-12);
    // Execute it (App. D): it reaches s3 at t = 6 exactly, from any initial abar.
    for (std::uint32_t abar0 = 0; abar0 < 4; ++abar0) {
      std::uint32_t s = 0, abar = abar0, reached = 0;
      for (std::uint32_t t = 0; t < 12 && !reached; ++t) {
        const std::uint32_t a = r.policy.act(m.schedule, t, abar, s);
        s = successor(m, s, a), abar = a;
        if (s == 3) reached = t + 1;
      }
      CHECK(reached == 6);
    }
  }
}

TEST_CASE("Figure 1 (ii): every stationary deterministic policy under persistence is strictly worse") {
  const Model m = make_figure1();
  const double optimum = std::pow(m.discount, 6) / (1 - m.discount);
  double best = -INFINITY;
  for (std::uint32_t code = 0; code < 256; ++code) {
    const std::vector<std::uint32_t> pi{code & 3, (code >> 2) & 3, (code >> 4) & 3, (code >> 6) & 3};
    const double v = rollout_stationary(m, pi);
    CHECK(v == 0.0);
    // The library's evaluation of the induced L-periodic policy agrees with the rollout.
    const EvaluationResult ev = evaluate_policy(m, stationary_policy(m.schedule, pi));
    CHECK(std::abs(ev.objective - v) <= ev.outcome.error_bound + 1e-12);
    best = std::max(best, v);
  }
  CHECK(best < optimum - 14.0);
}

TEST_CASE("Figure 1: the naive policy (optimal without persistence) loops between s0 and s1") {
  Model flat = make_figure1();
  for (auto& f : flat.factors) f.persistence = 1;
  flat.rebuild_schedule();
  SolveOptions o;
  o.limits.tolerance = 1e-11;
  const SolveResult r = solve_ap_pi(flat, o);
  CHECK(r.outcome.converged());
  CHECK(std::abs(r.objective - std::pow(0.95, 3) / 0.05) <= r.outcome.error_bound);
  CHECK(r.outcome.error_bound <= 1e-11);
  std::vector<std::uint32_t> naive(4);
  for (std::uint32_t s = 0; s < 4; ++s) naive[s] = r.policy.actions[0][s];
  CHECK(naive[0] == 3);  // (1,1)
  CHECK(naive[1] == 1);  // (0,1)
  const Model m = make_figure1();
  std::set<std::uint32_t> visited;
  CHECK(rollout_stationary(m, naive, &visited) == 0.0);
  CHECK(visited == std::set<std::uint32_t>{0, 1});
}

TEST_CASE("Figure 1: the naive policy's chain reaches exactly {s0, s1}, AP-PI's reaches s3") {
  const Model m = make_figure1();
  Model flat = m;
  for (auto& f : flat.factors) f.persistence = 1;
  flat.rebuild_schedule();
  const SolveResult naive = solve_ap_pi(flat);
  std::vector<std::uint32_t> pi(4);
  for (std::uint32_t s = 0; s < 4; ++s) pi[s] = naive.policy.actions[0][s];
  const Reachability rn = reachable_states(m, stationary_policy(m.schedule, pi));
  CHECK(rn.state_reached == std::vector<bool>{true, true, false, false});
  const Reachability ra = reachable_states(m, solve_ap_pi(m).policy);
  CHECK(ra.state_reached[3]);
  CHECK(ra.states_reached() == 4);
  CHECK(ra.nodes == 4 * (1 + 4 + 2 + 2 + 2 + 4));  // |S| * sum_t X_t for c = (2, 3)
}
