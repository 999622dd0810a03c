// A single factor with persistence k is the k-step repeat-action MDP: transitions P_a^k,
// rewards sum_{i<k} gamma^i P_a^i R_a and discount gamma^k (Sec. 5, [13]). The test builds
// that MDP densely and solves it by value iteration, independently of the library.
#include <doctest/doctest.h>

#include <Eigen/Dense>

#include "apsolve/solvers.hpp"
#include "reference.hpp"
#include "solver_configs.hpp"

using namespace apsolve;

namespace {
std::vector<double> repeat_action_optimum(const Model& m, std::uint32_t k) {
  const std::uint32_t S = m.num_states(), A = m.num_actions();
  const double g = m.discount;
  std::vector<Eigen::MatrixXd> Pk(A);
  std::vector<Eigen::VectorXd> Rk(A);
  for (std::uint32_t a = 0; a < A; ++a) {
    Eigen::MatrixXd P = Eigen::MatrixXd::Zero(S, S);
    Eigen::VectorXd R(S);
    for (std::uint32_t s = 0; s < S; ++s) {
      const auto row = m.row(s, a);
      R[s] = m.reward[row];
      for (auto j = m.transitions.row_start()[row]; j < m.transitions.row_start()[row + 1]; ++j)
        P(s, m.transitions.column()[j]) = m.transitions.value()[j];
    }
    Eigen::MatrixXd Pi = Eigen::MatrixXd::Identity(S, S);
    Rk[a] = Eigen::VectorXd::Zero(S);
    for (std::uint32_t i = 0; i < k; ++i) {
      Rk[a] += std::pow(g, i) * Pi * R;
      Pi = Pi * P;
    }
    Pk[a] = Pi;
  }
  const double gk = std::pow(g, k);
  Eigen::VectorXd v = Eigen::VectorXd::Zero(S);
  for (int it = 0; it < 20000; ++it) {
    Eigen::VectorXd best = Eigen::VectorXd::Constant(S, -INFINITY);
    for (std::uint32_t a = 0; a < A; ++a) best = best.cwiseMax(Rk[a] + gk * Pk[a] * v);
    const double d = (best - v).cwiseAbs().maxCoeff();
    v = best;
    if (d < 1e-14) break;
  }
  return {v.data(), v.data() + S};
}
}  // namespace

TEST_CASE("single-factor persistence k equals the k-step repeat-action MDP") {
  std::uint64_t seed = 5;
  for (std::uint32_t k : {2u, 3u, 5u}) {
    for (std::uint32_t n : {2u, 4u}) {
      const Model m = ref::random_model(7, {n}, {k}, 3, 0.9, seed++);
      REQUIRE(m.period() == k);
      const std::vector<double> expect = repeat_action_optimum(m, k);
      for (const auto& cfg : ref::all_configs()) {
        CAPTURE(cfg.name);
        CAPTURE(k);
        const SolveResult r = ref::run(cfg, m);
        CHECK(r.outcome.converged());
        for (std::uint32_t s = 0; s < m.num_states(); ++s) {
          CHECK(r.values[s] == doctest::Approx(expect[s]).epsilon(1e-8));
          CHECK(std::abs(r.values[s] - expect[s]) <= r.outcome.error_bound + 1e-10);
        }
        // Between decision points nothing is free: the policy must keep the action.
        for (std::uint32_t t = 1; t < k; ++t) CHECK(m.schedule.free_count(t) == 1);
      }
    }
  }
}
