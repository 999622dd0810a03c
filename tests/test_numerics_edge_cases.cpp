// Numerical edge cases for every solver configuration: discount 0 and 0.9999, one state, one
// action, all-zero and all-negative rewards, absorbing and unreachable states. Each answer must
// lie within its certified bound of an independent long-double solve; a run stopped by its
// iteration or sweep cap must say so (status, converged = false) and its bound must still hold.
#include <doctest/doctest.h>

#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "apsolve/solvers.hpp"
#include "reference.hpp"
#include "solver_configs.hpp"
#include "test_support.hpp"

using namespace apsolve;

namespace {

using Real = long double;

// V*(s) at phase 0 by policy iteration on the augmented MDP (phase, state, previous action),
// each evaluation an exact dense solve in long double (Gaussian elimination, partial pivoting).
std::vector<double> long_double_optimum(const Model& m) {
  std::vector<std::uint32_t> n, c;
  for (const auto& f : m.factors) n.push_back(f.values.size()), c.push_back(f.persistence);
  const std::uint32_t L = static_cast<std::uint32_t>(ref::lcm_of(c));
  const std::uint32_t S = m.num_states(), A = m.num_actions();
  const std::size_t N = std::size_t{L} * S * A;
  auto id = [&](std::uint32_t t, std::uint32_t s, std::uint32_t p) { return (std::size_t{t} * S + s) * A + p; };
  std::vector<std::uint32_t> choice(N, 0);  // proposed action in each augmented state
  std::vector<Real> V(N, 0);
  const Real g = m.discount;
  for (int round = 0; round < 200; ++round) {
    // Evaluate: (I - g P) V = r, dense.
    std::vector<Real> M(N * N, 0), b(N, 0);
    for (std::uint32_t t = 0; t < L; ++t)
      for (std::uint32_t s = 0; s < S; ++s)
        for (std::uint32_t p = 0; p < A; ++p) {
          const std::size_t i = id(t, s, p);
          const std::uint32_t a = ref::gamma_proj(t, p, choice[i], n, c);
          const std::uint64_t r = m.row(s, a);
          M[i * N + i] += 1;
          b[i] = m.reward[r];
          for (std::uint64_t j = m.transitions.row_start()[r]; j < m.transitions.row_start()[r + 1]; ++j)
            M[i * N + id((t + 1) % L, m.transitions.column()[j], a)] -= g * Real(m.transitions.value()[j]);
        }
    for (std::size_t k = 0; k < N; ++k) {
      std::size_t piv = k;
      for (std::size_t i = k + 1; i < N; ++i)
        if (std::fabs(M[i * N + k]) > std::fabs(M[piv * N + k])) piv = i;
      if (piv != k) {
        for (std::size_t j = 0; j < N; ++j) std::swap(M[k * N + j], M[piv * N + j]);
        std::swap(b[k], b[piv]);
      }
      for (std::size_t i = k + 1; i < N; ++i) {
        const Real f = M[i * N + k] / M[k * N + k];
        if (f == 0) continue;
        for (std::size_t j = k; j < N; ++j) M[i * N + j] -= f * M[k * N + j];
        b[i] -= f * b[k];
      }
    }
    for (std::size_t k = N; k-- > 0;) {
      Real acc = b[k];
      for (std::size_t j = k + 1; j < N; ++j) acc -= M[k * N + j] * V[j];
      V[k] = acc / M[k * N + k];
    }
    // Improve, switching only on a clear gain so that ties cannot cycle.
    bool changed = false;
    for (std::uint32_t t = 0; t < L; ++t)
      for (std::uint32_t s = 0; s < S; ++s)
        for (std::uint32_t p = 0; p < A; ++p) {
          const std::size_t i = id(t, s, p);
          auto q_of = [&](std::uint32_t q) {
            const std::uint32_t a = ref::gamma_proj(t, p, q, n, c);
            const std::uint64_t r = m.row(s, a);
            Real acc = m.reward[r];
            for (std::uint64_t j = m.transitions.row_start()[r]; j < m.transitions.row_start()[r + 1]; ++j)
              acc += g * Real(m.transitions.value()[j]) * V[id((t + 1) % L, m.transitions.column()[j], a)];
            return acc;
          };
          const Real current = q_of(choice[i]);
          for (std::uint32_t q = 0; q < A; ++q)
            if (q_of(q) > current + 1e-15L * (1 + std::fabs(current))) {
              choice[i] = q;
              changed = true;
              break;
            }
        }
    if (!changed) break;
    REQUIRE(round < 199);
  }
  std::vector<double> out(S);
  for (std::uint32_t s = 0; s < S; ++s) out[s] = static_cast<double>(V[id(0, s, 0)]);
  return out;
}

// A model from explicit rows: next[s][a] lists (successor, probability), reward[s][a].
Model make_model(double discount, std::vector<std::uint32_t> sizes, std::vector<std::uint32_t> persistence,
                 const std::vector<std::vector<support::Row>>& next, const std::vector<std::vector<double>>& reward) {
  Model m;
  m.name = "edge";
  m.discount = discount;
  m.states = index_names(static_cast<std::uint32_t>(next.size()));
  for (std::size_t k = 0; k < sizes.size(); ++k)
    m.factors.push_back({"f" + std::to_string(k), index_names(sizes[k]), persistence[k]});
  m.rebuild_schedule();
  TransitionBuilder b;
  for (std::size_t s = 0; s < next.size(); ++s) {
    REQUIRE(next[s].size() == m.num_actions());
    for (std::size_t a = 0; a < next[s].size(); ++a) {
      b.add_row(next[s][a]);
      m.reward.push_back(reward[s][a]);
    }
    b.end_state();
  }
  m.transitions = b.finish();
  m.initial.assign(next.size(), 0.0);
  m.initial[0] = 1.0;
  return m;
}

// A random model with the given rewards' sign: +1 any, 0 all zero, -1 all negative.
Model random_with_rewards(double discount, int sign, std::uint64_t seed) {
  Model m = ref::random_model(4, {2, 2}, {2, 3}, 2, discount, seed);
  std::mt19937_64 rng(seed);
  for (double& r : m.reward) {
    if (sign == 0) r = 0.0;
    if (sign < 0) r = -1.0 - double(rng() % 1000) / 100.0;
  }
  return m;
}

SolveResult solve(const ref::SolverConfig& cfg, const Model& m, double tolerance,
                  std::uint64_t max_iterations = 2'000'000) {
  SolveOptions o;
  o.limits.tolerance = tolerance;
  o.evaluation = cfg.evaluation;
  o.limits.max_iterations = max_iterations;
  o.limits.max_sweeps = 100'000'000;
  return cfg.value_iteration ? solve_ap_vi(m, o) : solve_ap_pi(m, o);
}

// Converged, bound at most the tolerance, and every value within the bound of the reference.
void check_certified(const Model& m, double tolerance, const char* what) {
  const std::vector<double> expect = long_double_optimum(m);
  for (const auto& cfg : ref::all_configs()) {
    CAPTURE(what);
    CAPTURE(cfg.name);
    const SolveResult r = solve(cfg, m, tolerance);
    REQUIRE(r.outcome.converged());
    CHECK(r.outcome.status == Status::converged);
    CHECK(r.outcome.error_bound <= tolerance);
    for (std::uint32_t s = 0; s < m.num_states(); ++s) {
      CAPTURE(s);
      CHECK(std::abs(r.values[s] - expect[s]) <= r.outcome.error_bound + 1e-12 * (1 + std::abs(expect[s])));
    }
  }
}

}  // namespace

TEST_CASE("numerics: the long-double reference reproduces Figure 1's gamma^6/(1-gamma)") {
  // Four states, s0 -(1,1)-> s1 -(0,1)-> s2 -(0,1)-> s3 (absorbing, reward 1), c = (2, 3).
  const support::Row to0{{0, 1.0}}, to1{{1, 1.0}}, to2{{2, 1.0}}, to3{{3, 1.0}};
  const Model m = make_model(0.95, {2, 2}, {2, 3},
                             {{to0, to0, to0, to1}, {to1, to2, to1, to0}, {to2, to3, to2, to2}, {to3, to3, to3, to3}},
                             {{0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}, {1, 1, 1, 1}});
  CHECK(long_double_optimum(m)[0] == doctest::Approx(std::pow(0.95, 6) / 0.05).epsilon(1e-14));
}

TEST_CASE("numerics: discount 0 gives V(s) = max_a R(s, a) exactly") {
  const Model m = random_with_rewards(0.0, +1, 31);
  for (const auto& cfg : ref::all_configs()) {
    CAPTURE(cfg.name);
    const SolveResult r = solve(cfg, m, 1e-10);
    REQUIRE(r.outcome.converged());
    for (std::uint32_t s = 0; s < m.num_states(); ++s) {
      double best = -INFINITY;
      for (std::uint32_t a = 0; a < m.num_actions(); ++a) best = std::max(best, m.reward[m.row(s, a)]);
      CHECK(std::abs(r.values[s] - best) <= r.outcome.error_bound + 1e-15);
    }
  }
  check_certified(m, 1e-10, "discount 0");
}

TEST_CASE("numerics: discount 0.9999 (values near 10^4, horizon 10^4 steps)") {
  const Model m = random_with_rewards(0.9999, +1, 32);
  check_certified(m, 1e-6, "discount 0.9999");
}

TEST_CASE("numerics: one state, and one action") {
  const support::Row stay{{0, 1.0}};
  // One state, two factors: V = max over the schedule of the reward stream.
  const Model one_state = make_model(0.9, {2, 3}, {2, 3}, {{stay, stay, stay, stay, stay, stay}},
                                     {{0.5, -1, 2, 0, 1, 1.5}});
  check_certified(one_state, 1e-10, "one state");
  for (const auto& cfg : ref::all_configs()) {
    const SolveResult r = solve(cfg, one_state, 1e-10);
    CHECK(r.values[0] == doctest::Approx(2.0 / 0.1).epsilon(1e-9));  // play a = 2 forever
  }
  // One action: nothing to choose, V = (I - gamma P)^-1 R.
  const Model one_action = make_model(0.8, {1}, {1}, {{{{1, 1.0}}}, {{{0, 0.5}, {1, 0.5}}}}, {{1.0}, {-2.0}});
  check_certified(one_action, 1e-10, "one action");
  // V1 = -2 + 0.8 (0.5 V0 + 0.5 V1), V0 = 1 + 0.8 V1  =>  V1 = -1.6 / 0.28, V0 = 1 + 0.8 V1.
  const double v1 = -1.6 / 0.28, v0 = 1 + 0.8 * v1;
  for (const auto& cfg : ref::all_configs()) {
    const SolveResult r = solve(cfg, one_action, 1e-10);
    CHECK(r.values[0] == doctest::Approx(v0).epsilon(1e-9));
    CHECK(r.values[1] == doctest::Approx(v1).epsilon(1e-9));
  }
}

TEST_CASE("numerics: all-zero rewards give zero values and a zero objective") {
  const Model m = random_with_rewards(0.95, 0, 33);
  for (const auto& cfg : ref::all_configs()) {
    CAPTURE(cfg.name);
    const SolveResult r = solve(cfg, m, 1e-10);
    REQUIRE(r.outcome.converged());
    for (double v : r.values) CHECK(std::abs(v) <= r.outcome.error_bound);
    CHECK(std::abs(r.objective) <= r.outcome.error_bound);
  }
  check_certified(m, 1e-10, "zero rewards");
}

TEST_CASE("numerics: all-negative rewards") {
  const Model m = random_with_rewards(0.95, -1, 34);
  check_certified(m, 1e-9, "negative rewards");
  for (const auto& cfg : ref::all_configs())
    for (double v : solve(cfg, m, 1e-9).values) CHECK(v < -1.0 / 0.05 + 1e-6);  // every reward <= -1
}

TEST_CASE("numerics: absorbing and unreachable states keep exact values") {
  // s0: absorbing, reward 1 (V = 1/(1-gamma)); s1: goes to s0 or s2 by action; s2: absorbing,
  // reward -1; s3: unreachable from s0 (nothing leads to it), it must still get its value.
  const support::Row to0{{0, 1.0}}, to2{{2, 1.0}}, mix{{1, 0.3}, {3, 0.7}};
  const Model m = make_model(0.9, {2}, {3}, {{to0, to0}, {to0, to2}, {to2, to2}, {mix, to2}},
                             {{1, 1}, {0, 0.5}, {-1, -1}, {0.25, 0}});
  check_certified(m, 1e-10, "absorbing and unreachable");
  for (const auto& cfg : ref::all_configs()) {
    const SolveResult r = solve(cfg, m, 1e-10);
    CHECK(r.values[0] == doctest::Approx(10.0).epsilon(1e-10));
    CHECK(r.values[2] == doctest::Approx(-10.0).epsilon(1e-10));
  }
}

TEST_CASE("numerics: a cap reached before convergence is reported, and the bound still holds") {
  const Model m = random_with_rewards(0.9999, +1, 35);
  const std::vector<double> expect = long_double_optimum(m);
  for (const auto& cfg : ref::all_configs()) {
    CAPTURE(cfg.name);
    const SolveResult r = solve(cfg, m, 1e-9, 2);
    CHECK_FALSE(r.outcome.converged());
    CHECK(r.outcome.status == Status::iteration_limit);
    CHECK(r.outcome.iterations == 2);
    CHECK(r.outcome.error_bound > 1e-9);  // the bound says it is not done
    for (std::uint32_t s = 0; s < m.num_states(); ++s)
      CHECK(std::abs(r.values[s] - expect[s]) <= r.outcome.error_bound + 1e-9);
  }
  // The sweep budget of AP-PI's evaluations is a cap too.
  SolveOptions o;
  o.limits.tolerance = 1e-9;
  o.evaluation = Evaluation::sweeps;
  o.limits.max_sweeps = 10;
  const SolveResult r = solve_ap_pi(m, o);
  CHECK_FALSE(r.outcome.converged());
  CHECK(r.outcome.status == Status::sweep_limit);
  for (std::uint32_t s = 0; s < m.num_states(); ++s)
    CHECK(std::abs(r.values[s] - expect[s]) <= r.outcome.error_bound + 1e-9);
}
