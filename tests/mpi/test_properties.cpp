// mpi::check_property against the independent reference (tests/reference/property_reference.hpp)
// and against the serial check_property, on Figure 1 and random models with labels (one with
// state-dependent choices), run under mpirun -n 1, 2 and 3: the bounded properties equal the
// serial ones to 1e-12 and the reference to 1e-9; Pmin and Pmax of F and U: the distributed
// enclosure contains the reference value, meets the tolerance and agrees with the serial one,
// and the returned policy achieves it (the reference's value of the chain it induces); Rmin
// and Rmax of F, also with zero-reward end components across the ranks and infinite values:
// enclosures that contain the reference value and meet the tolerance, infinite where it is,
// and by policy iteration over the ranks in a few sweeps where interval iteration needs 10^5;
// Rmax and Rmin of LRA (S) on multichain models: enclosures that contain the reference's
// multichain policy iteration value (ref::long_run_average), as the serial ones do.
#include <doctest/doctest.h>
#include <petscsys.h>

#include <algorithm>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/mpi/distributed.hpp"
#include "apsolve/mpi/partition.hpp"
#include "apsolve/properties.hpp"
#include "property_reference.hpp"
#include "reference.hpp"

using namespace apsolve;

namespace {

Model labelled(Model m) {
  Label goal{"goal", {}}, safe{"safe", {}};
  for (std::uint32_t s = 0; s < m.num_states(); ++s) {
    if (s % 7 == 3) goal.states.push_back(s);
    if (s % 3 != 1) safe.states.push_back(s);
  }
  m.labels = {goal, safe};
  return m;
}

Model random_labelled(std::uint32_t states, std::vector<std::uint32_t> sizes, std::vector<std::uint32_t> c,
                      std::uint32_t successors, std::uint64_t seed) {
  RandomOptions o;
  o.states = states, o.sizes = std::move(sizes), o.persistence = std::move(c);
  o.successors = successors, o.seed = seed, o.uniform_initial = true;
  return labelled(make_random(o));
}

// End components among the undecided states for Pmax: state 0 the goal, 1 a trap (both
// absorbing); joint action 0 walks a ring (states 2 .. h-1 and h .. S-1, h the middle), so
// each ring is an end component spread over the ranks; every other action reaches the goal
// with q, the other ring's state opposite with r, else the trap (q, r vary with s and a).
Model two_rings(std::uint32_t states, std::vector<std::uint32_t> sizes, std::vector<std::uint32_t> c,
                std::uint64_t seed) {
  Model m = random_labelled(states, std::move(sizes), std::move(c), 2, seed);
  const std::uint32_t S = m.num_states(), h = 2 + (S - 2) / 2;
  TransitionBuilder b;
  for (std::uint32_t s = 0; s < S; ++s) {
    for (std::uint32_t a = 0; a < m.num_actions(); ++a) {
      if (s <= 1) {
        b.add_entry(s, 1.0);
      } else if (a == 0) {
        b.add_entry(s + 1 == h ? 2 : s + 1 == S ? h : s + 1, 1.0);
      } else {
        const double q = 0.05 + 0.4 * ((s * 7 + a * 13) % 11) / 10.0, r = 0.1 + 0.3 * ((s * 5 + a * 3) % 7) / 6.0;
        const std::uint32_t other = s < h ? h + (s - 2) % (S - h) : 2 + (s - h) % (h - 2);
        b.add_entry(0, q), b.add_entry(1, 1.0 - q - r), b.add_entry(other, r);
      }
      b.end_row();
    }
    b.end_state();
  }
  m.transitions = b.finish();
  m.labels = {{"goal", {0}}, {"safe", {}}};
  for (std::uint32_t s = 0; s < S; ++s)
    if (s % 5 != 4) m.labels[1].states.push_back(s);
  m.initial.assign(S, 1.0 / S);
  return m;
}

// Zero-reward end components for Rmin, spread over the ranks, and infinite values: two_rings
// with joint action 0 (the ring walk) earning 0 and the others 1 .. 2; where (s + a) % 3 == 0
// the trap's share stays, elsewhere it moves on along the ring. The trap (state 1) is infinite
// for both; Rmax is infinite on the rings (walk forever), Rmin finite where an exit without the
// trap is reachable for free.
Model zero_rings(std::uint32_t states, std::vector<std::uint32_t> sizes, std::vector<std::uint32_t> c,
                 std::uint64_t seed) {
  Model m = two_rings(states, std::move(sizes), std::move(c), seed);
  const std::uint32_t S = m.num_states(), A = m.num_actions(), h = 2 + (S - 2) / 2;
  TransitionBuilder b;
  for (std::uint32_t s = 0; s < S; ++s) {
    const std::uint32_t next = s + 1 == h ? 2 : s + 1 == S ? h : s + 1;
    for (std::uint32_t a = 0; a < A; ++a) {
      m.reward[std::uint64_t{s} * A + a] = s <= 1 || a == 0 ? 0.0 : 1.0 + ((s * 3 + a) % 5) / 4.0;
      if (s <= 1) {
        b.add_entry(s, 1.0);
      } else if (a == 0) {
        b.add_entry(next, 1.0);
      } else {
        const double q = 0.05 + 0.4 * ((s * 7 + a * 13) % 11) / 10.0, r = 0.1 + 0.3 * ((s * 5 + a * 3) % 7) / 6.0;
        const std::uint32_t other = s < h ? h + (s - 2) % (S - h) : 2 + (s - h) % (h - 2);
        b.add_entry(0, q), b.add_entry(other, r), b.add_entry((s + a) % 3 == 0 ? 1 : next, 1.0 - q - r);
      }
      b.end_row();
    }
    b.end_state();
  }
  m.transitions = b.finish();
  return m;
}

// The goal every k-th state: expected rewards of a few steps, which the distributed value
// iteration reaches in a few hundred sweeps (on goal = s mod 7 = 3, Rmax of the first random
// model is 39096, a million sweeps: right, but slow for a test).
Model goal_every(Model m, std::uint32_t k) {
  m.labels[0].states.clear();
  for (std::uint32_t s = 0; s < m.num_states(); s += k) m.labels[0].states.push_back(s);
  return m;
}

// State st's reference value `exact` lies in the distributed (d) and the serial (s) enclosures,
// give or take `slack`, and the two midpoints agree to the tolerance.
void check_encloses(double exact, const PropertyResult& d, const PropertyResult& s, std::uint32_t st, double slack,
                    double tolerance) {
  CHECK(d.lower_values[st] <= exact + slack);
  CHECK(exact <= d.upper_values[st] + slack);
  CHECK(s.lower_values[st] <= exact + slack);
  CHECK(exact <= s.upper_values[st] + slack);
  CHECK(std::abs(d.values[st] - s.values[st]) <= tolerance);
}

// R[F] at every state against the reference: infinite on both sides where it is (counted in
// `infinite`), else check_encloses (counted in `finite`).
void check_reward_states(const Model& model, const Property& prop, const PropertyResult& d, const PropertyResult& s,
                         double tolerance, int& infinite, int& finite) {
  const ref::PropertyValues r =
      ref::reach_reward(model, satisfying_states(model, prop.goal), prop.direction == Direction::max);
  for (std::uint32_t st = 0; st < model.num_states(); ++st) {
    CAPTURE(st);
    if (std::isinf(r.values[st])) {
      CHECK(std::isinf(d.lower_values[st]));
      CHECK(std::isinf(s.lower_values[st]));
      ++infinite;
      continue;
    }
    ++finite;
    check_encloses(r.values[st], d, s, st, 1e-9 * (1.0 + std::abs(r.values[st])), tolerance);
  }
}

// Checks props(model) of every model with apsolve-mpi on all ranks and, on rank 0, serially
// with the same options: both converged, the same product, then compare(model, prop, options,
// distributed, serial). Returns the properties compared (on rank 0; 0 elsewhere).
template <class Props, class Compare>
int on_all_ranks(std::span<const Model> models, Props&& props, Compare&& compare, PropertyOptions o = {}) {
  o.limits.threads = 1;
  int rank = 0, checked = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  for (const Model& model : models) {
    const mpi::RowRange g = mpi::row_range(PETSC_COMM_WORLD, model.num_states());
    const mpi::DistributedOperators ops(PETSC_COMM_WORLD, mpi::slice_rows(model, g.first, g.count), model.num_states(), 1);
    for (const std::string& text : props(model)) {
      CAPTURE(model.name);
      CAPTURE(text);
      const Property prop = parse_property(text);
      const PropertyResult d = mpi::check_property(ops, prop, o);
      if (rank != 0) continue;
      const PropertyResult s = check_property(model, prop, o);
      CHECK(d.outcome.converged());
      CHECK(d.product_nodes == s.product_nodes);
      CHECK(d.product_rows == s.product_rows);
      compare(model, prop, o, d, s);
      ++checked;
    }
  }
  return checked;
}

}  // namespace

TEST_CASE("distributed R[F] agrees with the reference and the serial check") {
  const Model models[] = {load_model(std::string(APSOLVE_SOURCE_DIR) + "/models/figure1.json"),
                          goal_every(random_labelled(60, {2, 3}, {1, 2}, 3, 5), 3),
                          goal_every(random_labelled(50, {2, 3}, {1, 1}, 2, 9), 2),
                          random_labelled(50, {2, 3}, {1, 1}, 2, 9),  // Rmax infinite but on the goal
                          goal_every(ref::with_random_mask(random_labelled(60, {2, 3}, {1, 2}, 3, 5), 0.4, 11), 3),
                          two_rings(26, {2, 2}, {2, 3}, 4),
                          zero_rings(26, {2, 2}, {2, 3}, 4),
                          zero_rings(31, {2, 2}, {1, 1}, 6)};
  int infinite = 0, finite = 0;
  const int checked = on_all_ranks(
      models, [](const Model&) { return std::vector<std::string>{"Rmin=? [ F \"goal\" ]", "Rmax=? [ F \"goal\" ]"}; },
      [&](const Model& model, const Property& prop, const PropertyOptions& o, const PropertyResult& d,
          const PropertyResult& s) {
        CHECK(d.outcome.error_bound <= o.limits.tolerance);
        CHECK((std::isinf(d.result) == std::isinf(s.result)));
        check_reward_states(model, prop, d, s, o.limits.tolerance, infinite, finite);
      });
  int rank = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  if (rank == 0) {
    CHECK(checked == 8 * 2);
    CHECK(infinite > 0);  // both conventions occur
    CHECK(finite > 0);
  }
}

// Policy iteration over the ranks (src/mpi/policy_iteration.cpp) answers R[F] in a few policy
// steps where the interval iteration needs 10^5 sweeps and more: Rmax of the first random model
// is 39096 (docs/mpi.md: 1.57e6 sweeps from the interval iteration at 1e-6, 9.95e4 at 1e-4), so
// with the sweeps capped at 10^4 only a certified policy iteration converges. Also on the
// zero-reward end components across the ranks (shared classes) and with persistence (1, 2),
// (2, 3): enclosures that contain the reference value and the serial one's midpoint.
TEST_CASE("distributed R[F] by policy iteration: few sweeps, enclosures around the reference") {
  const Model models[] = {random_labelled(60, {2, 3}, {1, 2}, 3, 5),
                          random_labelled(40, {2, 2}, {2, 3}, 3, 7),
                          zero_rings(26, {2, 2}, {2, 3}, 4),
                          zero_rings(31, {2, 2}, {1, 1}, 6)};
  PropertyOptions options;
  options.limits = limits_with_tolerance(1e-4);
  options.limits.max_iterations = 10'000;
  int checked_infinite = 0, checked_finite = 0;
  const int checked = on_all_ranks(
      models, [](const Model&) { return std::vector<std::string>{"Rmin=? [ F \"goal\" ]", "Rmax=? [ F \"goal\" ]"}; },
      [&](const Model& model, const Property& prop, const PropertyOptions& o, const PropertyResult& d,
          const PropertyResult& s) {
        CHECK(d.outcome.error_bound <= o.limits.tolerance);
        CHECK(d.outcome.iterations <= 40);  // policy steps (+ a few sweeps), not 10^4
        check_reward_states(model, prop, d, s, o.limits.tolerance, checked_infinite, checked_finite);
      },
      options);
  int rank = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  if (rank == 0) {
    CHECK(checked == 4 * 2);
    CHECK(checked_finite > 0);
  }
}

TEST_CASE("distributed properties agree with the reference and the serial check") {
  const Model models[] = {load_model(std::string(APSOLVE_SOURCE_DIR) + "/models/figure1.json"),
                          random_labelled(60, {2, 3}, {1, 2}, 3, 5),
                          random_labelled(45, {2, 2}, {2, 3}, 2, 8),
                          ref::with_random_mask(random_labelled(60, {2, 3}, {1, 2}, 3, 5), 0.4, 11),
                          two_rings(26, {2, 2}, {2, 3}, 4)};
  const char* bounded[] = {"Pmax=? [ F<=6 \"goal\" ]", "Pmin=? [ F<=7 \"goal\" ]", "Rmax=? [ C<=5 ]",
                           "Rmin=? [ C<=4 ]"};
  const char* unbounded[] = {"Pmin=? [ F \"goal\" ]", "Pmin=? [ !\"deadlock\" U \"goal\" ]", "Pmax=? [ F \"goal\" ]",
                             "Pmax=? [ !\"deadlock\" U \"goal\" ]"};
  const char* labelled_only[] = {"Pmax=? [ \"safe\" U<=5 \"goal\" ]", "Pmin=? [ \"safe\" U \"goal\" ]",
                                 "Pmin=? [ F \"goal\" | !\"safe\" ]", "Pmax=? [ \"safe\" U \"goal\" ]"};
  auto props = [&](const Model& model) {
    std::vector<std::string> all;
    for (const char* t : bounded) all.emplace_back(t);
    for (const char* t : unbounded) all.emplace_back(t);
    for (const char* t : labelled_only)
      if (model.labels.size() > 1) all.emplace_back(t);
    return all;
  };
  const int checked = on_all_ranks(models, props, [](const Model& model, const Property& prop, const PropertyOptions& o,
                                                     const PropertyResult& d, const PropertyResult& s) {
    const std::vector<char> goal = satisfying_states(model, prop.goal), hold = satisfying_states(model, prop.hold);
    const bool maximise = prop.direction == Direction::max;
    const bool reward = prop.measure == Measure::reward;
    if (prop.bounded()) {
      const ref::PropertyValues r = ref::bounded(model, reward ? std::vector<char>(model.num_states(), 1) : hold, goal,
                                                 static_cast<std::uint32_t>(*prop.step_bound), reward, maximise);
      CHECK(std::abs(d.result - s.result) <= 1e-12);
      for (std::uint32_t st = 0; st < model.num_states(); ++st) {
        CHECK(std::abs(d.values[st] - s.values[st]) <= 1e-12);
        CHECK(std::abs(d.values[st] - r.values[st]) <= 1e-9);
      }
      CHECK(d.steps.actions == s.steps.actions);
      CHECK(d.policy.actions == s.policy.actions);
    } else {
      const ref::PropertyValues r = ref::reach_probability(model, hold, goal, maximise);
      const std::vector<double> achieved = ref::policy_reach_probability(model, d.policy, hold, goal);
      CHECK(d.outcome.error_bound <= o.limits.tolerance);
      for (std::uint32_t st = 0; st < model.num_states(); ++st) {
        check_encloses(r.values[st], d, s, st, 1e-12, o.limits.tolerance);
        CHECK(std::abs(achieved[st] - r.values[st]) <= 1e-5);
      }
    }
  });
  int rank = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  if (rank == 0) CHECK(checked == 5 * 8 + 4 * 4);
}

TEST_CASE("distributed R[LRA] agrees with the reference and the serial check on multichain models") {
  // Deterministic random models (one successor) are multichain: many cycles, different gains;
  // two_rings has absorbing goal and trap and rings across the ranks; one masked model, one
  // without persistence, Figure 1.
  const Model models[] = {load_model(std::string(APSOLVE_SOURCE_DIR) + "/models/figure1.json"),
                          random_labelled(24, {2, 3}, {1, 2}, 1, 3),
                          random_labelled(20, {2, 3}, {1, 2}, 2, 5),
                          random_labelled(40, {2, 2}, {1, 1}, 1, 7),
                          ref::with_random_mask(random_labelled(20, {2, 3}, {1, 2}, 1, 5), 0.4, 11),
                          two_rings(12, {2, 2}, {2, 3}, 4)};
  int multichain = 0;
  const int checked = on_all_ranks(
      models, [](const Model&) { return std::vector<std::string>{"Rmax=? [ LRA ]", "Rmin=? [ S ]"}; },
      [&](const Model& model, const Property& prop, const PropertyOptions& o, const PropertyResult& d,
          const PropertyResult& s) {
        const ref::PropertyValues r = ref::long_run_average(model, prop.direction != Direction::min);
        CHECK(d.outcome.error_bound <= o.limits.tolerance);
        const auto [lo, hi] = std::minmax_element(r.values.begin(), r.values.end());
        multichain += *hi - *lo > 1e-3;
        for (std::uint32_t st = 0; st < model.num_states(); ++st) {
          CAPTURE(st);
          const double slack = 1e-9 * (1.0 + std::abs(r.values[st]));
          check_encloses(r.values[st], d, s, st, slack, o.limits.tolerance);
        }
      });
  int rank = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  if (rank == 0) {
    CHECK(checked == 6 * 2);
    CHECK(multichain >= 5);  // different gains in different end components
  }
}
