// The properties' reference (tests/reference/property_reference.*) on probabilities as small as
// 1e-12: the shrunk proofs-check case (a held 1e-12 loop to the goal, where the reference
// said 0 and then 1.00006), values strictly inside (0, 1) behind such loops, and Pmax <= 1
// exactly with the library's certified bounds around the reference on the zero-probs twist;
// Pmin's expected steps per node (pmin_steps) where a held node is undecided at a state whose
// phase-0 Pmin is 0; a policy's expected steps until Pmax or R[F] is decided (policy_steps,
// policy_reward_steps: Rmin).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "apsolve/generators.hpp"
#include "property_reference.hpp"
#include "property_support.hpp"

namespace {

using apsolve::Model;
using namespace property_support;
constexpr double kInf = std::numeric_limits<double>::infinity();
const double kTiny = std::ldexp(1.0, -40);  // 9.1e-13, rows with it sum to 1 exactly

Model held(Model m, std::uint32_t c) {
  m.factors[0].persistence = c;
  m.rebuild_schedule();
  return m;
}

// proofs-check's shrunk counterexample (seed 1, random #36 zero-probs): state 0 is the goal;
// in state 1 action 0 loops for ever and action 1 reaches the goal with p, else loops.
Model loop_case(double p, std::uint32_t c, double loop_reward = 1.0) {
  Model m = hand_model(
      2, 2,
      [&](std::uint32_t s, std::uint32_t a) -> support::Row {
        if (s == 0) return {{a == 0 ? 1u : 0u, 1.0}};
        if (a == 0) return {{1, 1.0}};
        return {{0, p}, {1, 1.0 - p}};
      },
      [&](std::uint32_t s, std::uint32_t a) { return s == 1 ? (a == 1 ? loop_reward : 1.0) : 0.0; });
  m.labels = {{"goal", {0}}};
  return held(m, c);
}

}  // namespace

TEST_CASE("property reference: a held 1e-12 loop to the goal reaches it with probability 1") {
  const std::vector<char> all{1, 1}, goal{1, 0};
  for (std::uint32_t c : {1u, 2u, 4u}) {
    INFO("c = ", c);
    const Model shrunk = loop_case(1e-12, c);
    // The geometric argument: (1 - p)^n -> 0, so holding action 1 reaches the goal surely.
    CHECK(ref::reach_probability(shrunk, all, goal, true).values == std::vector<double>{1.0, 1.0});
    CHECK(ref::reach_probability(shrunk, all, goal, false).values == std::vector<double>{1.0, 0.0});
    // Rmin: 1 per step, the expected number of steps is 1/p = 2^40 (p exact, rows sum to 1).
    const Model exact = loop_case(kTiny, c);
    const std::vector<double> rmin = ref::reach_reward(exact, goal, false).values;
    CHECK(rmin[0] == 0.0);
    CHECK(rmin[1] == doctest::Approx(std::ldexp(1.0, 40)).epsilon(1e-13));
    CHECK(ref::reach_reward(exact, goal, true).values[1] == kInf);  // action 0 never arrives
    // The library agrees; a free 1e-12 loop makes Rmin 0, certified (its proper policy is
    // found on the graph: the loop's sum of entries, 1 - 1e-12, did not count as leaving).
    check_contains(check(shrunk, "Pmax=? [ F \"goal\" ]"), {1.0, 1.0}, 1e-9);
    const Model free_loop = loop_case(1e-12, c, 0.0);
    CHECK(ref::reach_reward(free_loop, goal, false).values == std::vector<double>{0.0, 0.0});
    check_contains(check(free_loop, "Rmin=? [ F \"goal\" ]"), {0.0, 0.0}, 1e-9);
  }
}

TEST_CASE("property reference: expected rewards of 1e12 that differ by 2 between actions") {
  // proofs-check's shrunk Rmin case (random #36 zero-probs), exits 2^-40: goal 1; from 0 and 2
  // action 1 goes to 3 (action 0: to the goal, resp. a loop), reward 1; 3 leaves for 4 with
  // 2^-40 under either action, reward 1 (action 0) or 0 (action 1); 4 goes to the goal at 0.
  const Model m = held(hand_model(
                           5, 2,
                           [](std::uint32_t s, std::uint32_t a) -> support::Row {
                             if (s == 0) return {{a == 0 ? 1u : 3u, 1.0}};
                             if (s == 1) return {{a == 0 ? 1u : 2u, 1.0}};
                             if (s == 2) return {{a == 0 ? 2u : 3u, 1.0}};
                             if (s == 3) return {{a, 0.0}, {3, 1.0 - kTiny}, {4, kTiny}};
                             return {{1, 1.0}};
                           },
                           [](std::uint32_t s, std::uint32_t a) { return s == 4 || (s == 3 && a == 1) ? 0.0 : 1.0; }),
                       2);
  const std::vector<char> goal{0, 1, 0, 0, 0};
  // Rmin: into 3 for 1 and hold action 1 there (free of charge): the reference once kept
  // action 0 (2^40) because its gain of -2 was below a tie margin relative to 1e12.
  CHECK(ref::reach_reward(m, goal, false).values == std::vector<double>{1.0, 0.0, 1.0, 0.0, 0.0});
  // Rmax: 2 may loop for ever (infinite); 3 pays 1 per step for 2^40 expected steps.
  const std::vector<double> rmax = ref::reach_reward(m, goal, true).values;
  CHECK(rmax[2] == kInf);
  CHECK(rmax[3] == doctest::Approx(std::ldexp(1.0, 40)).epsilon(1e-13));
  // From 0: 1 into 3, arriving at phase 1 with action 1 held (free), then 2^40 - 1 more.
  CHECK(rmax[0] == doctest::Approx(std::ldexp(1.0, 40)).epsilon(1e-13));
}

TEST_CASE("property reference: values strictly inside (0, 1) behind 1e-12 exits") {
  // 0 goal, 1 trap (both absorbing); in 2 action 0 falls into the trap, action 1 exits to the
  // goal and to the trap with 2^-40 each and loops otherwise: Pmax = 1/2 exactly, Pmin = 0.
  Model m = hand_model(
      3, 2,
      [](std::uint32_t s, std::uint32_t a) -> support::Row {
        if (s < 2) return {{s, 1.0}};
        if (a == 0) return {{1, 1.0}};
        return {{0, kTiny}, {1, kTiny}, {2, 1.0 - 2 * kTiny}};
      },
      [](std::uint32_t, std::uint32_t a) { return a == 1 ? 0.5 : 2.0; });
  m.labels = {{"goal", {0}}};
  const std::vector<char> all{1, 1, 1}, goal{1, 0, 0};
  for (std::uint32_t c : {1u, 3u}) {
    INFO("c = ", c);
    const Model h = held(m, c);
    CHECK(ref::reach_probability(h, all, goal, true).values == std::vector<double>{1.0, 0.0, 0.5});
    CHECK(ref::reach_probability(h, all, goal, false).values == std::vector<double>{1.0, 0.0, 0.0});
    // The policy that holds action 1 attains 1/2 too (the reference's own chain evaluation).
    apsolve::PeriodicPolicy hold1;  // phase t > 0 has a column per held value (2 of them)
    for (std::uint32_t t = 0; t < h.period(); ++t) hold1.actions.emplace_back(t == 0 ? 3 : 6, 1u);
    CHECK(ref::policy_reach_probability(h, hold1, all, goal)[2] == 0.5);
  }
}

TEST_CASE("property reference: Pmax <= 1 and the certified bounds contain it on 1e-12 rows") {
  // proofs-check's zero-probs twist on random models: in each row the first successor's mass
  // moves to the second, a third gets 1e-12 (so rows sum to 1 only up to rounding).
  std::uint32_t checked = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    apsolve::RandomOptions o;
    o.states = 4 + seed % 2, o.sizes = {2, 2}, o.persistence = seed % 2 ? std::vector<std::uint32_t>{2, 4}
                                                                        : std::vector<std::uint32_t>{1, 3};
    o.successors = 3, o.seed = 11362942038928708221ull + seed, o.reward_min = 0.0;
    Model base = apsolve::make_random(o);
    const std::uint32_t S = base.num_states(), A = base.num_actions();
    apsolve::TransitionBuilder b;
    for (std::uint32_t s = 0; s < S; ++s) {
      for (std::uint32_t a = 0; a < A; ++a) {
        support::Row row = support::row_of(base, s, a);
        if (row.size() >= 3) {
          row[1].second += row[0].second, row[0].second = 0.0;
          row[1].second += row[2].second - 1e-12, row[2].second = 1e-12;
        }
        b.add_row(row);
      }
      b.end_state();
    }
    base.transitions = b.finish();
    base.has_discount = false, base.discount = 1.0;
    for (std::uint32_t mask = 1; mask < (1u << S); mask += 3) {  // goal sets
      Model m = base;
      std::vector<char> goal(S, 0), all(S, 1);
      m.labels = {{"goal", {}}};
      for (std::uint32_t s = 0; s < S; ++s)
        if (mask >> s & 1) goal[s] = 1, m.labels[0].states.push_back(s);
      INFO("seed ", o.seed, ", goal mask ", mask);
      const std::vector<double> mx = ref::reach_probability(m, all, goal, true).values;
      const std::vector<double> mn = ref::reach_probability(m, all, goal, false).values;
      for (std::uint32_t s = 0; s < S; ++s) {
        CHECK(mx[s] <= 1.0);
        CHECK(mn[s] >= 0.0);
        CHECK(mn[s] <= mx[s]);
      }
      check_contains(check(m, "Pmax=? [ F \"goal\" ]"), mx, 1e-9);
      check_contains(check(m, "Pmin=? [ F \"goal\" ]"), mn, 1e-9);
      ++checked;
    }
  }
  CHECK(checked >= 60);
}

TEST_CASE("property reference: Pmin's expected steps count the held nodes whose state has phase-0 Pmin = 0") {
  // 0 goal, 4 trap (absorbing); from 1 action 0 goes to 2, action 1 to 3; in 2 action 0 exits
  // to the goal and to the trap with 2^-40 each and returns to 1 otherwise, action 1 falls
  // into the trap; 3 is 2 with the actions swapped. Free at 2 and 3 (c = 1), the minimiser
  // falls into the trap: Pmin = 0 everywhere but the goal. Held (c = 2), the action chosen at
  // 1 is the one that exits at phase 1: Pmin(1) = 1/2, while 2 and 3 keep phase-0 Pmin = 0.
  Model m = hand_model(
      5, 2,
      [](std::uint32_t s, std::uint32_t a) -> support::Row {
        if (s == 0 || s == 4) return {{s, 1.0}};
        if (s == 1) return {{2 + a, 1.0}};
        if (a == (s == 2 ? 0u : 1u)) return {{0, kTiny}, {4, kTiny}, {1, 1.0 - 2 * kTiny}};
        return {{4, 1.0}};
      },
      [](std::uint32_t, std::uint32_t) { return 1.0; });
  m.labels = {{"goal", {0}}};
  const std::vector<char> all(5, 1), goal{1, 0, 0, 0, 0};
  CHECK(ref::reach_probability(m, all, goal, false).values == std::vector<double>{1.0, 0.0, 0.0, 0.0, 0.0});
  CHECK(ref::pmin_steps(m, all, goal) == 0.0);  // nothing undecided
  const Model h = held(m, 2);
  const std::vector<double> pmin = ref::reach_probability(h, all, goal, false).values;
  CHECK(pmin[1] == doctest::Approx(0.5).epsilon(1e-15));
  CHECK(pmin[2] == 0.0);
  CHECK(pmin[3] == 0.0);
  // Undecided: (0, 1, *), (1, 2, held 0), (1, 3, held 1). From (0, 1): T = 2 + (1 - 2p) T, so
  // T = 1 / p = 2^40 steps. Marking the states 2 and 3 decided (their phase-0 Pmin) at every
  // phase, as proofs-check once did, counts 1.
  CHECK(ref::pmin_steps(h, all, goal) == doctest::Approx(std::ldexp(1.0, 40)).epsilon(1e-13));
  const std::vector<double> state_level = ref::reach_reward(h, {1, 0, 1, 1, 1}, true).values;
  CHECK(*std::max_element(state_level.begin(), state_level.end()) == 1.0);
  // Outside hold, 2 decides (1, 2, held 0): Pmin(1) = 0, and (1, 3, held 1) leaves in 1 step.
  CHECK(ref::pmin_steps(h, {1, 1, 0, 1, 1}, goal) == 1.0);
}

TEST_CASE("property reference: a policy's expected steps until Pmax decides (policy_steps)") {
  // As above, but action 0 in state 2 loops there for ever (an end component, Pmax = 1/2):
  // holding action 1 leaves the undecided state 2 with probability 2 * 2^-40 per step.
  Model m = hand_model(
      3, 2,
      [](std::uint32_t s, std::uint32_t a) -> support::Row {
        if (s < 2) return {{s, 1.0}};
        if (a == 0) return {{2, 1.0}};
        return {{0, kTiny}, {1, kTiny}, {2, 1.0 - 2 * kTiny}};
      },
      [](std::uint32_t, std::uint32_t) { return 1.0; });
  m.labels = {{"goal", {0}}};
  const std::vector<char> all{1, 1, 1}, goal{1, 0, 0};
  for (std::uint32_t c : {1u, 3u}) {
    INFO("c = ", c);
    const Model h = held(m, c);
    const ref::Digits d(h);
    const apsolve::PeriodicPolicy hold0 = ref::stationary_policy(h, d, {0, 0, 0});
    const apsolve::PeriodicPolicy hold1 = ref::stationary_policy(h, d, {1, 1, 1});
    CHECK(ref::policy_steps(h, hold0, all, goal) == kInf);  // stays in state 2
    // T = 1 + (1 - 2e) T: T = 1 / (2e) = 2^39 from every node that executes action 1; with c = 3,
    // (phase 1, state 2, held 0) executes 0 twice first: 2^39 + 2.
    CHECK(ref::policy_steps(h, hold1, all, goal) == doctest::Approx(std::ldexp(1.0, 39) + (c == 3 ? 2 : 0)).epsilon(1e-15));
    // Outside hold state 2 is decided (Pmax = 0): nothing undecided.
    CHECK(ref::policy_steps(h, hold0, {1, 1, 0}, goal) == 0.0);
    // The library's policy is the one that leaves (the end component walked to its exit).
    const PropertyResult r = check(h, "Pmax=? [ F \"goal\" ]");
    CHECK(ref::policy_steps(h, r.policy, all, goal) == doctest::Approx(std::ldexp(1.0, 39) + (c == 3 ? 2 : 0)).epsilon(1e-15));
  }
}

TEST_CASE("property reference: a policy's expected steps until the goal (policy_reward_steps, Rmin)") {
  // loop_case: in state 1 action 1 reaches the goal with 2^-40 (1 per step), action 0 loops.
  const std::vector<char> goal{1, 0};
  for (std::uint32_t c : {1u, 2u}) {
    INFO("c = ", c);
    const Model h = loop_case(kTiny, c);
    const ref::Digits d(h);
    const double T = std::ldexp(1.0, 40) + (c == 2 ? 1 : 0);  // c = 2: (phase 1, held 0) loops once first
    CHECK(ref::policy_reward_steps(h, ref::stationary_policy(h, d, {0, 1}), goal) == doctest::Approx(T).epsilon(1e-15));
    CHECK(ref::policy_reward_steps(h, ref::stationary_policy(h, d, {0, 0}), goal) == kInf);
    // With state 1 the goal too nothing is undecided.
    CHECK(ref::policy_reward_steps(h, ref::stationary_policy(h, d, {0, 0}), {1, 1}) == 0.0);
    const PropertyResult r = check(h, "Rmin=? [ F \"goal\" ]");
    CHECK(ref::policy_reward_steps(h, r.policy, goal) == doctest::Approx(T).epsilon(1e-15));
  }
}
