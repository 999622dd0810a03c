// Shared by the property tests (test_properties.cpp, test_property_routes.cpp,
// test_masked_properties.cpp): the models with labels and no discount they check, the
// containment of a reference in an enclosure, and the two routes of --compare.
#pragma once
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "apsolve/baselines.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/properties.hpp"
#include "apsolve/request.hpp"
#include "reference.hpp"
#include "test_support.hpp"

namespace property_support {

using apsolve::Model;
using apsolve::PropertyResult;

inline apsolve::PropertyOptions options(double tol = 1e-9) {
  apsolve::PropertyOptions o;
  o.limits.tolerance = tol;
  return o;
}

inline PropertyResult check(const Model& m, const std::string& text, double tol = 1e-9) {
  return apsolve::check_property(m, text, options(tol));
}

inline Model figure1(std::uint32_t cx = 2, std::uint32_t cy = 3) {
  Model m = apsolve::make_figure1();
  m.factors[0].persistence = cx, m.factors[1].persistence = cy;
  m.rebuild_schedule();
  m.labels = {{"goal", {3}}, {"start", {0}}};
  return m;
}

// A hand model: one factor with `actions` values, rows from `row(s, a)` (successor, probability)
// and rewards from `reward(s, a)`.
inline Model hand_model(std::uint32_t S, std::uint32_t actions,
                 const std::function<support::Row(std::uint32_t, std::uint32_t)>& row,
                 const std::function<double(std::uint32_t, std::uint32_t)>& reward) {
  Model m;
  m.name = "hand";
  m.discount = 1.0, m.has_discount = false;
  m.states = apsolve::index_names(S);
  m.factors = {{"a", apsolve::index_names(actions), 1}};
  m.rebuild_schedule();
  apsolve::TransitionBuilder b;
  for (std::uint32_t s = 0; s < S; ++s) {
    for (std::uint32_t a = 0; a < actions; ++a) {
      b.add_row(row(s, a));
      m.reward.push_back(reward(s, a));
    }
    b.end_state();
  }
  m.transitions = b.finish();
  m.initial.assign(S, 0.0);
  m.initial[0] = 1.0;
  return m;
}

// A reference random model with state 0 an absorbing goal, state 1 an absorbing trap,
// rewards made non-negative, and labels goal = {0}, safe = the states of even index and 1.
inline Model property_model(std::uint32_t S, std::vector<std::uint32_t> sizes, std::vector<std::uint32_t> c,
                     std::uint32_t succ, std::uint64_t seed) {
  const Model r = ref::random_model(S, sizes, c, succ, 0.9, seed);
  Model m = r;
  apsolve::TransitionBuilder b;
  const auto& P = r.transitions;
  for (std::uint32_t s = 0; s < S; ++s) {
    for (std::uint32_t a = 0; a < r.num_actions(); ++a) {
      const std::uint64_t row = r.row(s, a);
      if (s <= 1) {
        b.add_entry(s, 1.0);
      } else {
        for (std::uint64_t j = P.row_start()[row]; j < P.row_start()[row + 1]; ++j)
          b.add_entry(P.column()[j], P.value()[j]);
      }
      b.end_row();
      m.reward[row] = std::abs(r.reward[row]) * (a % 3 == 0 ? 0.0 : 1.0);  // some zero-reward choices
    }
    b.end_state();
  }
  m.transitions = b.finish();
  m.discount = 1.0, m.has_discount = false;
  apsolve::Label safe{"safe", {}};
  for (std::uint32_t s = 0; s < S; ++s)
    if (s % 2 == 0 || s == 1) safe.states.push_back(s);
  m.labels = {{"goal", {0}}, safe};
  return m;
}

// Every state's reference value lies in the result's enclosure, whose width meets the tolerance.
inline void check_contains(const PropertyResult& r, const std::vector<double>& reference, double tol) {
  REQUIRE(reference.size() == r.values.size());
  CHECK(r.outcome.converged());
  for (std::size_t s = 0; s < reference.size(); ++s) {
    INFO("state ", s, ": reference ", reference[s], ", bounds [", r.lower_values[s], ", ", r.upper_values[s], "]");
    if (std::isinf(reference[s])) {
      CHECK(std::isinf(r.values[s]));
      continue;
    }
    const double slack = 1e-9 * (1.0 + std::abs(reference[s]));  // the reference's own rounding
    CHECK(r.lower_values[s] <= reference[s] + slack);
    CHECK(reference[s] <= r.upper_values[s] + slack);
    CHECK(r.upper_values[s] - r.lower_values[s] <= tol);
  }
}


// Case `seed` of the random family the reference tests share: 6 states, two factors of 2
// values, persistences (1, 1), (2, 3) or (2, 1) by seed mod 3, and the masks of its labels.
struct RandomCase {
  Model m;
  std::vector<char> goal, safe, all;
};
inline RandomCase random_case(std::uint64_t seed) {
  const std::vector<std::uint32_t> c = seed % 3 == 0 ? std::vector<std::uint32_t>{1, 1}
                                       : seed % 3 == 1 ? std::vector<std::uint32_t>{2, 3}
                                                       : std::vector<std::uint32_t>{2, 1};
  RandomCase rc{property_model(6, {2, 2}, c, 2 + seed % 2, seed), {}, {}, {}};
  const std::uint32_t S = rc.m.num_states();
  rc.goal.assign(S, 0), rc.safe.assign(S, 0), rc.all.assign(S, 1);
  rc.goal[0] = 1;
  for (std::uint32_t s : rc.m.labels[1].states) rc.safe[s] = 1;
  return rc;
}

inline apsolve::Request property_request(const std::string& text, double tol) {
  apsolve::Request r;
  r.limits.tolerance = tol;
  r.property = text;
  return r;
}

// --compare on a property: rows ap-pi and augmented with overlapping enclosures (equal values
// where exact), the other baselines skipped with their reason. Returns the two rows.
inline std::vector<apsolve::CompareRow> compare_routes(const Model& m, const std::string& text, double tol) {
  const apsolve::Comparison c = apsolve::compare(m, property_request(text, tol));
  REQUIRE(c.rows.size() == 1 + apsolve::baseline_names().size());
  std::vector<apsolve::CompareRow> routes;
  for (const apsolve::CompareRow& row : c.rows) {
    if (row.method == "ap-pi" || row.method == apsolve::kPropertyBaseline) {
      CHECK(row.skipped.empty());
      CHECK(row.converged);
      routes.push_back(row);
    } else {
      CHECK(row.skipped == "answers the discounted objective only");
    }
  }
  REQUIRE(routes.size() == 2);
  const apsolve::CompareRow &ap = routes[0], &aug = routes[1];
  CHECK(ap.method == "ap-pi");
  INFO(text, ": ap-pi [", ap.lower, ", ", ap.upper, "], augmented [", aug.lower, ", ", aug.upper, "]");
  if (std::isinf(ap.objective) || std::isinf(aug.objective)) {
    CHECK(ap.objective == aug.objective);
  } else {
    CHECK(ap.lower <= aug.upper + 1e-12);  // one true value lies in both
    CHECK(aug.lower <= ap.upper + 1e-12);
    CHECK(ap.upper - ap.lower <= tol);
    CHECK(aug.upper - aug.lower <= tol);
  }
  CHECK(c.reference.method == "property");
  return routes;
}

// apsolve simulate on a property's result: its policy, and where bounded the step rules read
// back from the solution's JSON (the stored form, as simulate reads them); 4000 episodes.
inline apsolve::SimulationResult simulate_stored(const Model& m, const PropertyResult& r, std::uint64_t horizon,
                                                 std::uint64_t seed) {
  apsolve::SimulationOptions so;
  so.episodes = 4000, so.horizon = horizon, so.seed = seed;
  const apsolve::Solution sol = apsolve::solution_from_json(
      apsolve::solution_to_json(apsolve::property_solution(m, r), m), "solution", m);
  apsolve::StepPolicy steps;
  if (r.property.bounded()) steps = sol.step_policy.value();
  if (r.property.bounded()) CHECK(steps.actions == r.steps.actions);
  return apsolve::simulate_property(m, r.property, r.policy, steps, so);
}

// The properties the simulation tests estimate on random models, both directions.
inline std::vector<std::string> simulated_properties() {
  std::vector<std::string> out;
  for (const char* dir : {"max", "min"})
    for (std::string p : {"P@=? [ F \"goal\" ]", "P@=? [ \"safe\" U \"goal\" ]", "P@=? [ \"safe\" U<=9 \"goal\" ]",
                          "R@=? [ F \"goal\" ]", "R@=? [ C<=9 ]"})
      out.push_back(p.replace(p.find('@'), 1, dir));
  return out;
}

}  // namespace property_support
