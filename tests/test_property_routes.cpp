// The AP route of a property (check_property: the (phase, state, fixed part) product) against
// the product route (the augmented baseline: the reached (phase, state, previous action) MDP),
// both through the front door's compare; and both against the independent reference.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "apsolve/baselines.hpp"
#include "apsolve/request.hpp"
#include "property_reference.hpp"
#include "property_support.hpp"

using apsolve::Model;
using namespace property_support;

TEST_CASE("property routes: Figure 1 under (2, 3), exact numbers on both routes") {
  const Model m = figure1();
  // Reached surely under persistence (README), and avoided surely by some policy.
  for (const auto& [p, value] : std::vector<std::pair<std::string, double>>{{"Pmax=? [ F \"goal\" ]", 1.0},
                                                                             {"Pmin=? [ F \"goal\" ]", 0.0}}) {
    const auto rows = compare_routes(m, p, 1e-9);
    CHECK(rows[0].lower == doctest::Approx(value));
    CHECK(rows[1].lower == doctest::Approx(value));
  }
  // Not before step 6 under (2, 3): F<=5 fails, F<=6 succeeds, on both routes, exactly.
  for (const auto& [k, value] : std::vector<std::pair<int, double>>{{5, 0.0}, {6, 1.0}}) {
    const auto rows = compare_routes(m, "Pmax=? [ F<=" + std::to_string(k) + " \"goal\" ]", 1e-12);
    CHECK(rows[0].objective == value);
    CHECK(rows[1].objective == value);
  }
  // The augmented route solves its own (larger) product: (t, s, prev) rather than (t, s, x).
  const auto rows = compare_routes(m, "Rmax=? [ C<=9 ]", 1e-12);
  CHECK(rows[0].objective == rows[1].objective);
  CHECK(rows[1].states > rows[0].states);
}

TEST_CASE("property routes: the product route agrees with the AP route and the reference on random models") {
  int checked = 0;
  for (std::uint64_t seed = 1; seed <= 9; ++seed) {
    const auto [m, goal, safe, all] = random_case(seed);
    INFO("seed ", seed);
    const double tol = 1e-8;
    for (bool mx : {true, false}) {
      const std::string dir = mx ? "max" : "min";
      // The augmented baseline's per-state enclosures hold the reference's values too.
      apsolve::BaselineOptions o;
      o.limits.tolerance = tol;
      const auto until = apsolve::solve_augmented_property(m, apsolve::parse_property("P" + dir + "=? [ \"safe\" U \"goal\" ]"), o);
      check_contains(until.result, ref::reach_probability(m, safe, goal, mx).values, tol);
      const auto reward = apsolve::solve_augmented_property(m, apsolve::parse_property("R" + dir + "=? [ F \"goal\" ]"), o);
      check_contains(reward.result, ref::reach_reward(m, goal, mx).values, tol);
      const auto bounded = apsolve::solve_augmented_property(m, apsolve::parse_property("P" + dir + "=? [ \"safe\" U<=7 \"goal\" ]"), o);
      check_contains(bounded.result, ref::bounded(m, safe, goal, 7, false, mx).values, 1e-12);
      for (const std::string& p : {"P" + dir + "=? [ F \"goal\" ]", "R" + dir + "=? [ F \"goal\" | \"safe\" ]",
                                   "R" + dir + "=? [ C<=6 ]", "R" + dir + "=? [ LRA ]"})
        compare_routes(m, p, tol);
      ++checked;
    }
  }
  CHECK(checked == 18);
}

TEST_CASE("property routes: the front door refuses other baselines and keeps the budget for augmented") {
  apsolve::Request r = property_request("Pmax=? [ F \"goal\" ]", 1e-6);
  r.method = "exhaustive";
  CHECK_THROWS_WITH_AS(apsolve::admit_request(r),
                       doctest::Contains("the exhaustive method answers the discounted objective only"),
                       apsolve::RequestError);
  r.method = apsolve::kPropertyBaseline;
  r.budget = 1;  // one byte: the augmented product cannot be built
  CHECK_NOTHROW(apsolve::admit_request(r));
  CHECK_THROWS_WITH_AS(apsolve::solve(figure1(), r), doctest::Contains("augmented: the problem would have"),
                       apsolve::ResourceError);
  r.method = "ap-pi";
  CHECK_THROWS_AS(apsolve::admit_request(r), apsolve::RequestError);  // ap-pi takes no budget
}
