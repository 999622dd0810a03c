// c = (1, ..., 1) reduces AP-PI to standard policy iteration (Remark after Eq. 2): the
// result must equal an independent dense policy iteration with LU solves.
#include <doctest/doctest.h>

#include <Eigen/Dense>

#include "apsolve/solvers.hpp"
#include "reference.hpp"
#include "solver_configs.hpp"

using namespace apsolve;

namespace {

// Howard's policy iteration on the flat MDP, dense.
std::vector<double> dense_policy_iteration(const Model& m) {
  const std::uint32_t S = m.num_states(), A = m.num_actions();
  std::vector<std::uint32_t> pi(S, 0);
  Eigen::VectorXd v(S);
  for (int it = 0; it < 1000; ++it) {
    Eigen::MatrixXd M = Eigen::MatrixXd::Identity(S, S);
    Eigen::VectorXd r(S);
    for (std::uint32_t s = 0; s < S; ++s) {
      const auto row = m.row(s, pi[s]);
      r[s] = m.reward[row];
      for (auto j = m.transitions.row_start()[row]; j < m.transitions.row_start()[row + 1]; ++j)
        M(s, m.transitions.column()[j]) -= m.discount * m.transitions.value()[j];
    }
    v = M.partialPivLu().solve(r);
    bool stable = true;
    for (std::uint32_t s = 0; s < S; ++s) {
      std::uint32_t best = pi[s];
      std::vector<double> vv(v.data(), v.data() + S);
      double bq = m.reward[m.row(s, best)] + m.discount * ref::row_dot(m, m.row(s, best), vv);
      for (std::uint32_t a = 0; a < A; ++a) {
        const double q = m.reward[m.row(s, a)] + m.discount * ref::row_dot(m, m.row(s, a), vv);
        if (q > bq + 1e-12) bq = q, best = a;
      }
      if (best != pi[s]) stable = false, pi[s] = best;
    }
    if (stable) break;
  }
  return {v.data(), v.data() + S};
}

// Puterman (1994), Sec. 3.1 / Example 6.4.1: two states; s1 has a11 (r=5, to s1 or s2 with
// probability 1/2) and a12 (r=10, to s2); s2 has a21 (r=-1, stay). With lambda = 0.95 the
// optimum is v*(s1) = -60/7 (a11) and v*(s2) = -20. FA-MDPs offer every action everywhere,
// so s2's second action repeats a21.
Model puterman_two_state() {
  Model m;
  m.name = "puterman-3.1";
  m.discount = 0.95;
  m.states = {"s1", "s2"};
  m.factors = {{"a", {"a1", "a2"}, 1}};
  m.rebuild_schedule();
  TransitionBuilder b;
  b.add_entry(0, 0.5), b.add_entry(1, 0.5), b.end_row();
  b.add_entry(1, 1.0), b.end_row();
  b.end_state();
  b.add_entry(1, 1.0), b.end_row();
  b.add_entry(1, 1.0), b.end_row();
  b.end_state();
  m.transitions = b.finish();
  m.reward = {5.0, 10.0, -1.0, -1.0};
  m.initial = {1.0, 0.0};
  return m;
}

}  // namespace

TEST_CASE("c = (1,...,1): AP-PI reproduces the textbook optimum of Puterman's example") {
  const Model m = puterman_two_state();
  for (const auto& cfg : ref::all_configs()) {
    CAPTURE(cfg.name);
    const SolveResult r = ref::run(cfg, m);
    CHECK(r.outcome.converged());
    CHECK(r.values[0] == doctest::Approx(-60.0 / 7.0).epsilon(1e-9));
    CHECK(r.values[1] == doctest::Approx(-20.0).epsilon(1e-9));
    CHECK(std::abs(r.values[0] + 60.0 / 7.0) <= r.outcome.error_bound + 1e-12);
    CHECK(r.policy.actions[0][0] == 0);  // a11 beats a12
  }
}

TEST_CASE("c = (1,...,1): AP-PI equals dense policy iteration on random models") {
  struct Shape { std::uint32_t S; std::vector<std::uint32_t> n; std::uint32_t succ; double g; };
  const std::vector<Shape> shapes{{6, {3}, 2, 0.9}, {9, {2, 3}, 3, 0.97}, {12, {2, 2, 2}, 1, 0.8},
                                  {5, {4, 2}, 5, 0.5}};
  std::uint64_t seed = 11;
  for (const Shape& sh : shapes) {
    const Model m = ref::random_model(sh.S, sh.n, std::vector<std::uint32_t>(sh.n.size(), 1), sh.succ, sh.g, seed++);
    REQUIRE(m.period() == 1);
    const std::vector<double> expect = dense_policy_iteration(m);
    for (const auto& cfg : ref::all_configs()) {
      CAPTURE(cfg.name);
      CAPTURE(sh.S);
      const SolveResult r = ref::run(cfg, m);
      CHECK(r.outcome.converged());
      for (std::uint32_t s = 0; s < m.num_states(); ++s) {
        CHECK(r.values[s] == doctest::Approx(expect[s]).epsilon(1e-8));
        CHECK(std::abs(r.values[s] - expect[s]) <= r.outcome.error_bound + 1e-12);
      }
    }
  }
}
