// The model generators: Figure 1's structure and its counterexample property (checked by an
// independent brute force over (state, phase, previous action)), make_random's determinism
// and row invariants, and the structured families' size formulas and dynamics.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <utility>
#include <vector>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "reference.hpp"
#include "test_support.hpp"

using namespace apsolve;

namespace {

using support::Row;
using support::row_of;

// Counts rows whose columns are not strictly increasing (so also not distinct).
void check_rows_sorted_distinct(const Model& m) {
  const auto& P = m.transitions;
  std::uint64_t bad = 0;
  for (std::uint64_t r = 0; r < P.num_rows(); ++r)
    for (std::uint64_t j = P.row_start()[r] + 1; j < P.row_start()[r + 1]; ++j)
      bad += P.column()[j - 1] >= P.column()[j];
  CHECK(bad == 0);
}

// Figure 1 with actions written as (x, y); a = 2x + y.
constexpr std::uint32_t act(std::uint32_t x, std::uint32_t y) { return 2 * x + y; }

// Gamma of Eq. 4 for c = (2, 3), written out independently of Schedule.
std::uint32_t gamma_fig1(std::uint32_t t, std::uint32_t prev, std::uint32_t proposed) {
  const std::uint32_t x = t % 2 == 0 ? proposed / 2 : prev / 2;
  const std::uint32_t y = t % 3 == 0 ? proposed % 2 : prev % 2;
  return act(x, y);
}

// The successor table of a deterministic four-state model, read from its rows once.
using Next = std::array<std::array<std::uint32_t, 4>, 4>;
Next successor_table(const Model& m) {
  Next next{};
  for (std::uint32_t s = 0; s < 4; ++s)
    for (std::uint32_t a = 0; a < 4; ++a) {
      const Row r = row_of(m, s, a);
      REQUIRE(r.size() == 1);
      next[s][a] = r[0].first;
    }
  return next;
}

}  // namespace

TEST_SUITE_BEGIN("generators");

TEST_CASE("figure1: states, factors and every P and R entry") {
  const Model m = make_figure1();
  m.check_consistency();
  CHECK(m.states == std::vector<std::string>{"s0", "s1", "s2", "s3"});
  REQUIRE(m.factors.size() == 2);
  CHECK(m.factors[0].name == "x");
  CHECK(m.factors[0].persistence == 2);
  CHECK(m.factors[1].name == "y");
  CHECK(m.factors[1].persistence == 3);
  CHECK(m.factors[0].values == std::vector<std::string>{"0", "1"});
  CHECK(m.period() == 6);
  CHECK(m.discount == 0.95);
  CHECK(m.initial == std::vector<double>{1, 0, 0, 0});
  // Expected successor of each (s, a) with a = 2x + y: (0,0), (0,1), (1,0), (1,1).
  const std::array<std::array<std::uint32_t, 4>, 4> next{
      {{0, 0, 0, 1}, {1, 2, 1, 0}, {2, 3, 2, 2}, {3, 3, 3, 3}}};
  for (std::uint32_t s = 0; s < 4; ++s)
    for (std::uint32_t a = 0; a < 4; ++a) {
      CAPTURE(s);
      CAPTURE(a);
      CHECK(row_of(m, s, a) == Row{{next[s][a], 1.0}});
      CHECK(m.reward[m.row(s, a)] == (s == 3 ? 1.0 : 0.0));
    }
  CHECK(m.action_label(act(1, 0)) == "(1,0)");
}

TEST_CASE("figure1: the c-persistent optimum is gamma^6/(1-gamma), reached by the plan") {
  const Model m = make_figure1();
  const Next next = successor_table(m);
  const double g = m.discount;
  // Value iteration over (phase, state, previous action): the exact c-persistent problem.
  std::vector<double> V(6 * 4 * 4, 0.0), W(V.size());
  auto at = [](std::uint32_t t, std::uint32_t s, std::uint32_t prev) {
    return (t * 4 + s) * 4 + prev;
  };
  for (int it = 0; it < 2000; ++it) {
    for (std::uint32_t t = 0; t < 6; ++t)
      for (std::uint32_t s = 0; s < 4; ++s)
        for (std::uint32_t prev = 0; prev < 4; ++prev) {
          double best = -1e300;
          for (std::uint32_t p = 0; p < 4; ++p) {
            const std::uint32_t a = gamma_fig1(t, prev, p);
            best = std::max(best, m.reward[m.row(s, a)] + g * V[at((t + 1) % 6, next[s][a], a)]);
          }
          W[at(t, s, prev)] = best;
        }
    std::swap(V, W);
  }
  const double optimum = std::pow(g, 6) / (1 - g);
  CHECK(V[at(0, 0, 0)] == doctest::Approx(optimum).epsilon(1e-12));
  CHECK(optimum == doctest::Approx(14.7018378125).epsilon(1e-12));

  // The plan of docs/figure1.md: each action respects Gamma and s3 is reached at t = 6.
  const std::array<std::uint32_t, 6> plan{act(1, 0), act(1, 0), act(1, 0),
                                          act(1, 1), act(0, 1), act(0, 1)};
  std::uint32_t s = 0, prev = plan[0];
  const std::array<std::uint32_t, 7> states{0, 0, 0, 0, 1, 2, 3};
  for (std::uint32_t t = 0; t < 6; ++t) {
    CHECK(s == states[t]);
    CHECK(gamma_fig1(t, prev, plan[t]) == plan[t]);
    CHECK(m.schedule.project_action(t, prev, plan[t]) == plan[t]);
    s = next[s][plan[t]];
    prev = plan[t];
  }
  CHECK(s == 3);
}

TEST_CASE("figure1: every stationary deterministic policy induces value 0") {
  const Model m = make_figure1();
  const Next next = successor_table(m);
  // Deterministic dynamics over 4 states x 6 phases x 4 previous actions: a trajectory that
  // has not reached s3 after 96 steps repeats and never will.
  for (std::uint32_t code = 0; code < 256; ++code) {
    const std::array<std::uint32_t, 4> pi{code & 3, (code >> 2) & 3, (code >> 4) & 3, code >> 6};
    std::uint32_t s = 0, prev = pi[0];
    bool reached = false;
    for (std::uint32_t t = 0; t < 200 && !reached; ++t) {
      const std::uint32_t a = gamma_fig1(t, prev, pi[s]);
      s = next[s][a];
      prev = a;
      reached = s == 3;
    }
    CAPTURE(code);
    CHECK_FALSE(reached);
  }
  // The naive policy (the c = (1,1) optimum) bounces s0 <-> s1 with action (1,1).
  const std::array<std::uint32_t, 4> naive{act(1, 1), act(0, 1), act(0, 1), act(0, 0)};
  std::uint32_t s = 0, prev = naive[0];
  for (std::uint32_t t = 0; t < 24; ++t) {
    CHECK(s == t % 2);
    const std::uint32_t a = gamma_fig1(t, prev, naive[s]);
    CHECK(a == act(1, 1));
    s = next[s][a];
    prev = a;
  }
}

TEST_CASE("figure1: without persistence the optimum is gamma^3/(1-gamma)") {
  const Model m = make_figure1();
  const Next next = successor_table(m);
  std::array<double, 4> V{};
  for (int it = 0; it < 2000; ++it) {
    std::array<double, 4> W{};
    for (std::uint32_t s = 0; s < 4; ++s) {
      W[s] = -1e300;
      for (std::uint32_t a = 0; a < 4; ++a)
        W[s] = std::max(W[s], m.reward[m.row(s, a)] + m.discount * V[next[s][a]]);
    }
    V = W;
  }
  CHECK(V[0] == doctest::Approx(std::pow(0.95, 3) / 0.05).epsilon(1e-12));
}

TEST_CASE("figure1: models/figure1.json loads to exactly make_figure1()") {
  const Model loaded = load_model(std::string(APSOLVE_SOURCE_DIR) + "/models/figure1.json");
  CHECK(ref::model_differences(loaded, make_figure1()) == "");
}

TEST_CASE("generated models survive the fa-mdp/1 writer and reader") {
  RandomOptions ro;
  ro.states = 6;
  ro.sizes = {2, 3};
  ro.persistence = {2, 3};
  const std::vector<Model> models{
      make_figure1(), make_random(ro), make_portfolio(PortfolioOptions{.drawdown = 2}),
      make_traffic(TrafficOptions{.rows = 1, .cols = 2, .persistence = {2, 3}, .capacity = 1})};
  for (const Model& m : models) {
    CAPTURE(m.name);
    const Model back = model_from_json(model_to_json(m), m.name);
    CHECK(back.states == m.states);
    CHECK(back.reward == m.reward);
    CHECK(back.initial == m.initial);
    CHECK(back.transitions.row_start() == m.transitions.row_start());
    // The writer keys `next` by state name; compare each row as a set of entries.
    std::uint64_t differing = 0;
    for (std::uint32_t s = 0; s < m.num_states(); ++s)
      for (std::uint32_t a = 0; a < m.num_actions(); ++a) {
        Row x = row_of(m, s, a), y = row_of(back, s, a);
        std::sort(y.begin(), y.end());
        differing += x != y;
      }
    CHECK(differing == 0);
  }
}

TEST_CASE("random: a seed names the same model, another seed a different one") {
  RandomOptions o;
  o.states = 40;
  o.sizes = {2, 3};
  o.persistence = {1, 2};
  o.successors = 4;
  o.seed = 7;
  const Model a = make_random(o), b = make_random(o);
  CHECK(ref::model_differences(a, b) == "");
  o.seed = 8;
  const Model c = make_random(o);
  CHECK(a.transitions.row_start() == c.transitions.row_start());  // same shape
  CHECK(a.transitions.column() != c.transitions.column());
  CHECK(a.transitions.value() != c.transitions.value());
  CHECK(a.reward != c.reward);
}

TEST_CASE("random: golden values pin the draw order across platforms") {
  RandomOptions o;
  o.states = 5;
  o.sizes = {2};
  o.persistence = {1};
  o.successors = 2;
  o.seed = 1;
  const Model m = make_random(o);
  // Regenerate with `apgen random --states 5 --sizes 2 --persistence 1 --successors 2
  // --seed 1` only when the documented draw order changes on purpose.
  const Row r0 = row_of(m, 0, 0), r1 = row_of(m, 0, 1);
  REQUIRE(r0.size() == 2);
  REQUIRE(r1.size() == 2);
  CHECK(r0[0].first == 0u);
  CHECK(r0[1].first == 2u);
  CHECK(r0[0].second == 0.95547969877876293);
  CHECK(m.reward[0] == 0.35089811378291946);
  CHECK(r1[0].first == 1u);
  CHECK(r1[1].first == 3u);
}

TEST_CASE("random: rows are stochastic, sorted, distinct and of the requested length") {
  RandomOptions o;
  o.states = 30;
  o.sizes = {3, 2, 2};
  o.persistence = {1, 2, 3};
  o.successors = 5;
  o.reward_min = -2.0;
  o.reward_max = 3.0;
  o.seed = 123;
  const Model m = make_random(o);
  m.check_consistency(1e-12);
  check_rows_sorted_distinct(m);
  CHECK(m.num_actions() == 12);
  CHECK(m.period() == 6);
  CHECK(m.transitions.nnz() == 30ull * 12 * 5);
  CHECK(m.transitions.nnz() == random_size(o).nnz);
  CHECK(std::all_of(m.transitions.value().begin(), m.transitions.value().end(),
                    [](double p) { return p > 0.0; }));
  CHECK(std::all_of(m.reward.begin(), m.reward.end(),
                    [](double r) { return r >= -2.0 && r <= 3.0; }));
  CHECK(m.initial[0] == 1.0);
  o.uniform_initial = true;
  const Model u = make_random(o);
  for (double p : u.initial) CHECK(p == doctest::Approx(1.0 / 30));
  // More successors than states: clamped to |S|, every state appears.
  o.states = 3;
  o.successors = 10;
  const Model d = make_random(o);
  CHECK(d.transitions.nnz() == 3ull * 12 * 3);
  d.check_consistency(1e-12);
}

TEST_CASE("random: successors == 1 gives a deterministic model") {
  RandomOptions o;
  o.states = 50;
  o.successors = 1;
  o.seed = 5;
  const Model m = make_random(o);
  m.check_consistency();
  CHECK(m.transitions.nnz() == m.transitions.num_rows());
  for (std::uint64_t r = 0; r < m.transitions.num_rows(); ++r)
    REQUIRE(m.transitions.row_start()[r] == r);
  CHECK(std::all_of(m.transitions.value().begin(), m.transitions.value().end(),
                    [](double p) { return p == 1.0; }));
  std::set<std::uint32_t> targets(m.transitions.column().begin(), m.transitions.column().end());
  CHECK(targets.size() > 10);  // not all rows to the same state
}

TEST_CASE("random: bad options and the memory guard are refused before allocating") {
  RandomOptions o;
  o.persistence = {1};
  CHECK_THROWS_AS(make_random(o), std::invalid_argument);  // 2 sizes, 1 persistence
  o = RandomOptions{};
  o.reward_min = 2;
  o.reward_max = 1;
  CHECK_THROWS_AS(make_random(o), std::invalid_argument);
  o = RandomOptions{};
  o.states = 100000;
  o.memory_limit = 1 << 20;
  CHECK_THROWS_AS(make_random(o), ResourceError);
}

TEST_CASE("uniform helpers: ranges and exact reproducibility") {
  std::mt19937_64 a(42), b(42);
  for (int i = 0; i < 1000; ++i) {
    const double u = uniform_unit(a);
    CHECK((u >= 0.0 && u < 1.0));
    CHECK(uniform_unit(b) == u);
    const std::uint64_t k = uniform_below(a, 7);
    CHECK(k < 7);
    CHECK(uniform_below(b, 7) == k);
  }
  CHECK(uniform_below(a, 1) == 0);
}

TEST_CASE("portfolio: sizes follow the formula and the model is consistent") {
  PortfolioOptions o;  // 2 assets, 3 levels, 3 regimes, 4 drawdown buckets
  const ModelSize z = portfolio_size(o);
  // |S| = R^m D = 36, |A| = n^m = 9, nnz = (R^m + 2m(R-1)R^(m-1)) ((n^m-1)(3D-2) + D)
  CHECK(z.states == 36);
  CHECK(z.actions == 9);
  CHECK(z.pairs == 324);
  CHECK(z.nnz == 33ull * 84);
  const Model m = make_portfolio(o);
  m.check_consistency(1e-12);
  check_rows_sorted_distinct(m);
  CHECK(m.num_states() == z.states);
  CHECK(m.num_actions() == z.actions);
  CHECK(m.transitions.nnz() == z.nnz);
  CHECK(m.period() == 4);
  for (const auto& opts :
       {PortfolioOptions{.persistence = {1, 2, 4},
       .levels = 2,
       .regimes = 2,
       .drawdown = 3,
       .regime_stay = 0.7,
       .return_low = -0.5,
       .volatility = {2.0}},
        PortfolioOptions{
            .persistence = {3}, .levels = 4, .regimes = 1, .drawdown = 1, .volatility = {1.0}},
        PortfolioOptions{.persistence = {1, 4}, .levels = 1, .regimes = 4, .drawdown = 5}}) {
    const Model p = make_portfolio(opts);
    p.check_consistency(1e-12);
    check_rows_sorted_distinct(p);
    const ModelSize s = portfolio_size(opts);
    CHECK(p.num_states() == s.states);
    CHECK(p.num_actions() == s.actions);
    CHECK(p.transitions.nnz() == s.nnz);
  }
}

TEST_CASE("portfolio: one row and reward computed by hand") {
  PortfolioOptions o;
  o.drawdown = 3;
  o.volatility = {3.0, 1.5};
  const Model m = make_portfolio(o);
  // State r = (2, 0), d = 1: index (2*3 + 0)*3 + 1 = 19. Levels (2, 1): a = 2*3 + 1 = 7.
  CHECK(m.states[19] == "r2-0.d1");
  // Weights 1/2 and 1/4; means 1.5 and -1; mean 0.5; variance 0.25*9 + 0.0625*2.25.
  CHECK(m.reward[m.row(19, 7)] == doctest::Approx(0.5 - 0.05 * 2.390625 - 0.25).epsilon(1e-14));
  // Regime: asset 1 may fall to (1,0) = tuple 3, asset 2 may rise to (2,1) = tuple 7, each
  // (1-0.8)/4 = 0.05; the blocked moves stay: tuple 6 with 0.9.
  // Drawdown: q = 0.5 * (0.5*3 + 0.25*1.5)/3 = 0.3125, bias = 0.8 * (0.5/0.75)/1.5 = 16/45.
  const double q = 0.3125, up = q * (1 + 16.0 / 45) / 2, down = q * (1 - 16.0 / 45) / 2;
  const std::array<std::pair<std::uint32_t, double>, 3> regimes{{{3, 0.05}, {6, 0.9}, {7, 0.05}}};
  Row expected;
  for (const auto& [rt, pr] : regimes)
    for (const auto& [dd, pd] : {std::pair{0u, up}, std::pair{1u, 1 - q}, std::pair{2u, down}})
      expected.emplace_back(rt * 3 + dd, pr * pd);
  const Row got = row_of(m, 19, 7);
  REQUIRE(got.size() == expected.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    CHECK(got[i].first == expected[i].first);
    CHECK(got[i].second == doctest::Approx(expected[i].second).epsilon(1e-14));
  }
  // All cash never moves the drawdown; only the regime changes.
  const Row cash = row_of(m, 19, 0);
  REQUIRE(cash.size() == 3);
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(cash[i].first == regimes[i].first * 3 + 1);
    CHECK(cash[i].second == doctest::Approx(regimes[i].second).epsilon(1e-14));
  }
  CHECK(m.reward[m.row(19, 0)] == doctest::Approx(-0.25));
}

TEST_CASE("traffic: sizes follow the formula and the model is consistent") {
  TrafficOptions o;  // the paper's 2x2 grid, c = (2,3,3,2), capacity 2
  const ModelSize z = traffic_size(o);
  // |S| = (C+1)^(2J), |A| = 2^J, nnz = |S||A| + |A| 2J C N^(2J-1)
  //       + |A|/2 ((rows+cols) C N^(2J-1) + (2J-rows-cols) C^2 N^(2J-2)), N = C+1.
  CHECK(z.states == 6561);
  CHECK(z.actions == 16);
  CHECK(z.pairs == 104976);
  CHECK(z.nnz == 104976ull + 559872 + 233280);
  const Model m = make_traffic(o);
  m.check_consistency(1e-12);
  check_rows_sorted_distinct(m);
  CHECK(m.transitions.nnz() == z.nnz);
  CHECK(m.period() == 6);
  CHECK(m.factors[1].name == "j0_1");
  CHECK(m.factors[1].persistence == 3);
  CHECK(m.action_label(1) == "(ns,ns,ns,ew)");
  for (const auto& opts : {TrafficOptions{.rows = 1,
                          .cols = 3,
                          .persistence = {1, 2, 3},
                          .capacity = 3,
                          .arrival = 0.02,
                          .service = 0.1},
                           TrafficOptions{.rows = 2,
                           .cols = 1,
                           .persistence = {2},
                           .capacity = 1,
                           .arrival = 0.05,
                           .service = 0.2},
                           TrafficOptions{.rows = 1,
                           .cols = 1,
                           .persistence = {1},
                           .capacity = 4,
                           .arrival = 0.1,
                           .service = 0.5}}) {
    const Model t = make_traffic(opts);
    t.check_consistency(1e-12);
    check_rows_sorted_distinct(t);
    const ModelSize s = traffic_size(opts);
    CHECK(t.num_states() == s.states);
    CHECK(t.num_actions() == s.actions);
    CHECK(t.transitions.nnz() == s.nnz);
  }
}

TEST_CASE("traffic: successor distributions computed by hand on a 1x2 corridor") {
  // Queues: j0 ns (stride 27), j0 ew (9), j1 ns (3), j1 ew (1); j0's ew flows into j1's ew.
  const Model m = make_traffic(TrafficOptions{.rows = 1, .cols = 2, .persistence = {2, 3}});
  // State (1,2,0,2) = 27 + 18 + 2 = 47. Arrivals possible at j0 ns (+27) and j1 ns (+3).
  CHECK(m.states[47] == "1.2/0.2");
  CHECK(m.reward[m.row(47, 0)] == -5.0);
  // a = (ew, ns): j0's ew discharge is blocked by the full j1 ew queue, j1 ns is empty.
  CHECK(row_of(m, 47, 2) == Row{{47, 1 - 0.06}, {50, 0.03}, {74, 0.03}});
  // a = (ns, ns): j0's ns car leaves the grid (47 - 27 = 20).
  const Row ns = row_of(m, 47, 0);
  REQUIRE(ns.size() == 4);
  CHECK(ns[0] == std::pair{20u, 0.15});
  CHECK(ns[1].first == 47);
  CHECK(ns[1].second == doctest::Approx(1 - 0.06 - 0.15).epsilon(1e-15));
  // a = (ew, ew): j1's ew car leaves the grid (46).
  CHECK(row_of(m, 47, 3)[0] == std::pair{46u, 0.15});
  // State (0,1,0,0) = 9, a = (ew, ns): the j0 ew car moves into j1's ew queue (9 - 9 + 1).
  const Row routed = row_of(m, 9, 2);
  REQUIRE(routed.size() == 6);
  CHECK(routed[0] == std::pair{1u, 0.15});
  CHECK(routed[1].first == 9);
  CHECK(routed[1].second == doctest::Approx(1 - 0.12 - 0.15).epsilon(1e-15));
  CHECK(routed[2] == std::pair{10u, 0.03});
  CHECK(routed[3] == std::pair{12u, 0.03});
  CHECK(routed[4] == std::pair{18u, 0.03});
  CHECK(routed[5] == std::pair{36u, 0.03});
  CHECK(m.initial[0] == 1.0);
}

TEST_CASE("structured families: bad options and the size guard") {
  TrafficOptions t;
  t.arrival = 0.1;  // 2*4*0.1 + 4*0.15 > 1
  CHECK_THROWS_AS(traffic_size(t), std::invalid_argument);
  t = TrafficOptions{};
  t.persistence = {1, 2};
  CHECK_THROWS_AS(make_traffic(t), std::invalid_argument);
  t = TrafficOptions{.rows = 3,
                     .cols = 3,
                     .persistence = {1},
                     .capacity = 3,
                     .arrival = 0.01,
                     .service = 0.05};  // 4^18 states: over 2^32
  CHECK_THROWS_AS(make_traffic(t), std::invalid_argument);
  t = TrafficOptions{.capacity = 3};
  t.memory_limit = 1 << 20;
  CHECK_THROWS_AS(make_traffic(t), ResourceError);
  PortfolioOptions p;
  p.volatility = {1, 2, 3};
  CHECK_THROWS_AS(make_portfolio(p), std::invalid_argument);
  p = PortfolioOptions{};
  p.regime_stay = 1.0;
  CHECK_THROWS_AS(make_portfolio(p), std::invalid_argument);
}

TEST_SUITE_END();
