// The naive approaches of Section 3 against AP-PI and against independent computations:
// augmented (Theorem 3) and augmented-history equal AP-PI; exhaustive equals AP-PI on
// deterministic models and is strictly worse on a designed stochastic one; naive and
// stationary score 0 on Figure 1 where AP-PI gets gamma^6/(1-gamma); budgets refuse.
#include <doctest/doctest.h>

#include <cmath>

#include "apsolve/baselines.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/solvers.hpp"
#include "reference.hpp"

using namespace apsolve;

namespace {

double ap_pi_objective(const Model& m) {
  SolveOptions o;
  o.limits.tolerance = 1e-10;
  return solve_ap_pi(m, o).objective;
}

// The policy a baseline writes, evaluated on its own, has the baseline's objective.
void check_written_policy(const Model& m, const BaselineResult& r) {
  TableLayout(m.schedule, m.num_states()).check(r.policy);
  if (!r.policy_exact) return;
  SolveOptions o;
  o.limits.tolerance = 1e-10;
  CHECK(evaluate_policy(m, r.policy, evaluation_options(o)).objective == doctest::Approx(r.objective).epsilon(1e-8));
}

// Two binary factors: a (c = 1) decides the reward at t = 1, b (c = 2) is inert, so L = 2.
// From s0 the agent lands in s1 or s2 with probability 1/2; a = 0 pays 1 in s1, a = 1 pays 1
// in s2; then absorbing s3. Closed-loop gets gamma, open-loop only gamma / 2.
Model open_loop_trap() {
  Model m;
  m.name = "open-loop-trap";
  m.discount = 0.9;
  m.states = index_names(4);
  m.factors = {{"a", index_names(2), 1}, {"b", index_names(2), 2}};
  m.rebuild_schedule();
  TransitionBuilder b;
  for (std::uint32_t s = 0; s < 4; ++s) {
    for (std::uint32_t act = 0; act < 4; ++act) {
      const std::uint32_t a = act / 2;  // first factor most significant
      if (s == 0) {
        b.add_entry(1, 0.5), b.add_entry(2, 0.5);
        m.reward.push_back(0.0);
      } else {
        b.add_entry(3, 1.0);
        m.reward.push_back((s == 1 && a == 0) || (s == 2 && a == 1) ? 1.0 : 0.0);
      }
      b.end_row();
    }
    b.end_state();
  }
  m.transitions = b.finish();
  m.initial = {1.0, 0.0, 0.0, 0.0};
  m.check_consistency();
  return m;
}

}  // namespace

TEST_CASE("standard PI equals value iteration on the model without persistence") {
  const Model m = ref::random_model(12, {2, 3}, {1, 1}, 3, 0.9, 5);
  StandardPiOptions o;
  o.limits.tolerance = 1e-11;
  const StandardPiResult r = solve_standard_pi(m.transitions, m.reward, m.discount, o);
  CHECK(r.outcome.converged());
  const auto v = ref::augmented_optimum(m);  // L = 1: plain value iteration
  for (std::uint32_t s = 0; s < m.num_states(); ++s) CHECK(r.values[s] == doctest::Approx(v[s]).epsilon(1e-9));
  CHECK(r.outcome.error_bound <= 1e-11);
}

TEST_CASE("augmented (Theorem 3) equals AP-PI and the dense reference on random models") {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    CAPTURE(seed);
    const Model m = ref::random_model(9, {2, 3}, {2, 3}, 3, 0.9, seed);
    const BaselineResult r = solve_augmented(m);
    CHECK(r.outcome.converged());
    const double opt = ref::dot_initial(m, ref::augmented_optimum(m));
    CHECK(r.objective == doctest::Approx(ap_pi_objective(m)).epsilon(1e-8));
    CHECK(r.objective == doctest::Approx(opt).epsilon(1e-8));
    CHECK(r.extra["augmented_objective"].get<double>() == doctest::Approx(opt).epsilon(1e-8));
    CHECK(r.solved.states <= std::uint64_t{6} * 9 * 6);
    check_written_policy(m, r);
  }
}

TEST_CASE("augmented equals AP-PI in the objective and every state value on 50 random models") {
  struct Shape {
    std::uint32_t S;
    std::vector<std::uint32_t> n, c;
    std::uint32_t succ;
    double g;
  };
  const std::vector<Shape> shapes{{5, {2}, {3}, 2, 0.9},          {6, {2, 2}, {2, 3}, 1, 0.95},
                                  {6, {2, 2}, {2, 3}, 3, 0.8},    {5, {3, 2}, {2, 4}, 2, 0.9},
                                  {4, {2, 2, 2}, {1, 2, 4}, 2, 0.7}, {4, {2, 3, 2}, {2, 3, 1}, 3, 0.99},
                                  {3, {2, 2, 2}, {2, 2, 3}, 2, 0.5}, {7, {3, 3}, {3, 1}, 4, 0.3},
                                  {8, {2}, {1}, 3, 0.9},          {5, {4, 2}, {2, 2}, 2, 0.95}};
  SolveOptions tight;
  tight.limits.tolerance = 1e-10;
  for (std::uint64_t k = 0; k < 50; ++k) {
    const Shape& sh = shapes[k % shapes.size()];
    CAPTURE(k);
    const Model m = ref::random_model(sh.S, sh.n, sh.c, sh.succ, sh.g, 1000 + k);
    const SolveResult pi = solve_ap_pi(m, tight);
    BaselineOptions o;
    o.limits.tolerance = 1e-10;
    const BaselineResult r = solve_augmented(m, o);
    REQUIRE(r.outcome.converged());
    CHECK(std::abs(r.objective - pi.objective) <= 1e-8 * (1 + std::abs(pi.objective)));
    REQUIRE(r.values.size() == m.num_states());
    // The augmented MDP solves only the nodes (phase, state, previous action) reachable from
    // the initial states with feasible actions Gamma_{t,prev}(a'); compare V(s) where some
    // (phase 0, s, .) is reachable.
    const std::uint32_t L = m.period(), S = m.num_states(), A = m.num_actions();
    const auto node = [&](std::uint64_t t, std::uint64_t st, std::uint64_t p) { return (t * S + st) * A + p; };
    std::vector<char> seen(std::size_t{L} * S * A, 0), at_phase0(S, 0);
    std::vector<std::uint64_t> queue;
    for (std::uint32_t st = 0; st < S; ++st)
      if (m.initial[st] > 0) seen[node(0, st, 0)] = 1, queue.push_back(node(0, st, 0));
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const std::uint32_t p = std::uint32_t(queue[q] % A), st = std::uint32_t(queue[q] / A % S),
                          t = std::uint32_t(queue[q] / A / S);
      if (t == 0) at_phase0[st] = 1;
      for (std::uint32_t prop = 0; prop < A; ++prop) {
        const std::uint32_t a = ref::gamma_proj(t, p, prop, sh.n, sh.c);
        for (auto j = m.transitions.row_start()[m.row(st, a)]; j < m.transitions.row_start()[m.row(st, a) + 1]; ++j) {
          const std::uint64_t nx = node((t + 1) % L, m.transitions.column()[j], a);
          if (!seen[nx]) seen[nx] = 1, queue.push_back(nx);
        }
      }
    }
    for (std::uint32_t s = 0; s < S; ++s)
      if (at_phase0[s]) CHECK(std::abs(r.values[s] - pi.values[s]) <= 1e-8 * (1 + std::abs(pi.values[s])));
  }
}

TEST_CASE("the shipped open-loop-trap model: exhaustive gamma/2, AP-PI gamma") {
  const Model m = load_model(std::string(APSOLVE_SOURCE_DIR) + "/models/open-loop-trap.json");
  const double g = m.discount;
  CHECK(solve_exhaustive(m).objective == doctest::Approx(g / 2).epsilon(1e-9));
  CHECK(ap_pi_objective(m) == doctest::Approx(g).epsilon(1e-9));
  CHECK(solve_augmented(m).objective == doctest::Approx(g).epsilon(1e-9));
}

TEST_CASE("augmented-history equals AP-PI (and is larger than augmented)") {
  const Model m = ref::random_model(5, {2, 2}, {1, 2}, 2, 0.9, 3);
  const BaselineResult h = solve_augmented_history(m), a = solve_augmented(m);
  CHECK(h.outcome.converged());
  CHECK(h.objective == doctest::Approx(ap_pi_objective(m)).epsilon(1e-8));
  CHECK(h.solved.states >= a.solved.states);
  check_written_policy(m, h);
}

TEST_CASE("exhaustive equals AP-PI on deterministic models") {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    CAPTURE(seed);
    const Model m = ref::random_model(7, {2, 2}, {2, 3}, 1, 0.9, seed);
    const BaselineResult r = solve_exhaustive(m);
    CHECK(r.outcome.converged());
    CHECK(r.extra["macro_actions"].get<std::uint64_t>() == 8 * 4);  // 2^(6/2) * 2^(6/3)
    CHECK(r.solved.actions == 7 * 32);
    CHECK(r.policy_exact);
    CHECK(r.objective == doctest::Approx(ap_pi_objective(m)).epsilon(1e-8));
    check_written_policy(m, r);
  }
  const Model f = make_figure1();
  const BaselineResult r = solve_exhaustive(f);
  CHECK(r.objective == doctest::Approx(std::pow(f.discount, 6) / (1 - f.discount)).epsilon(1e-9));
}

TEST_CASE("exhaustive (open-loop) is strictly worse than AP-PI on a stochastic model") {
  const Model m = open_loop_trap();
  const BaselineResult r = solve_exhaustive(m);
  const double g = m.discount;
  CHECK(r.objective == doctest::Approx(g / 2).epsilon(1e-9));
  CHECK(ap_pi_objective(m) == doctest::Approx(g).epsilon(1e-9));
  CHECK(r.objective < ap_pi_objective(m) - 0.4);
  check_written_policy(m, r);
  // And open-loop is never better than AP-PI on random stochastic models.
  const Model q = ref::random_model(6, {2, 2}, {1, 2}, 3, 0.9, 11);
  CHECK(solve_exhaustive(q).objective <= ap_pi_objective(q) + 1e-8);
}

TEST_CASE("naive and stationary score 0 on Figure 1, AP-PI gamma^6/(1-gamma)") {
  const Model m = make_figure1();
  const double g = m.discount;
  const BaselineResult n = solve_naive(m);
  CHECK(n.objective == doctest::Approx(0.0));
  CHECK(n.extra["unconstrained_objective"].get<double>() == doctest::Approx(std::pow(g, 3) / (1 - g)).epsilon(1e-9));
  const BaselineResult s = solve_stationary(m);
  CHECK(s.extra["search"] == "enumeration");
  CHECK(s.extra["evaluations"].get<std::uint64_t>() == 256);
  CHECK(s.objective == doctest::Approx(0.0));
  CHECK(ap_pi_objective(m) == doctest::Approx(std::pow(g, 6) / (1 - g)).epsilon(1e-9));
  check_written_policy(m, n);
  check_written_policy(m, s);
}

TEST_CASE("stationary: local search between naive and AP-PI, never above enumeration") {
  const Model m = ref::random_model(4, {2, 2}, {2, 3}, 2, 0.9, 7);
  BaselineOptions enumerate, local;
  local.enumeration_limit = 0;
  const BaselineResult e = solve_stationary(m, enumerate), l = solve_stationary(m, local);
  CHECK(e.extra["search"] == "enumeration");
  CHECK(l.extra["search"] == "coordinate ascent");
  CHECK(l.objective <= e.objective + 1e-9);
  CHECK(l.objective >= solve_naive(m).objective - 1e-9);
  CHECK(e.objective <= ap_pi_objective(m) + 1e-9);
}

TEST_CASE("budget refusals name the size and allocate nothing") {
  const Model m = make_figure1();
  BaselineOptions tiny;
  tiny.limits.memory_limit = 1000;
  for (const char* name : {"exhaustive", "augmented", "augmented-history"}) {
    CAPTURE(name);
    try {
      solve_baseline(name, m, tiny);
      FAIL("no refusal");
    } catch (const ResourceError& e) {
      const std::string msg = e.what();
      CHECK(msg.find(name) == 0);
      CHECK(msg.find("budget") != std::string::npos);
      CHECK(msg.find("rows") != std::string::npos);
    }
  }
  CHECK(exhaustive_size(m).actions == 4 * 32);
  CHECK(macro_action_count(m) == 32);
}
