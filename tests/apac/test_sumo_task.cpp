// The SUMO 2x2-grid task: layout and persistence as in docs/sumo-task.md, bounded rewards
// that match the waiting times, seeded determinism, the light setting in the observation and
// in SUMO's signal, two instances interleaved, reset, and a (reported, not asserted) speed of
// both scenarios.
#include <doctest/doctest.h>

#ifdef APSOLVE_WITH_SUMO_TASK
#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <vector>

#include "apsolve/apac/sumo_task.hpp"

namespace {

using apsolve::apac::Env;
using apsolve::apac::make_sumo_task;
using apsolve::apac::SumoScenario;
using apsolve::apac::SumoTask;
using apsolve::apac::SumoTaskOptions;

constexpr std::uint32_t kObs = SumoTask::kJunctionObservation;

SumoTask& sumo(Env& env) {
  auto* task = dynamic_cast<SumoTask*>(&env);
  REQUIRE(task != nullptr);
  return *task;
}

// One-hot setting per junction, drawn uniformly.
std::vector<float> random_action(std::mt19937_64& rng) {
  std::vector<float> a(16, 0.0f);
  for (std::uint32_t k = 0; k < 4; ++k) a[4 * k + rng() % 4] = 1.0f;
  return a;
}

std::vector<float> constant_action(std::uint32_t setting) {
  std::vector<float> a(16, 0.0f);
  for (std::uint32_t k = 0; k < 4; ++k) a[4 * k + setting] = 1.0f;
  return a;
}

struct Rollout {
  std::vector<float> observations;
  std::vector<double> rewards;
};

// Interleavable: reset() then step(i) for i = 0, 1, ...
struct Runner {
  std::unique_ptr<Env> env = make_sumo_task();
  std::mt19937_64 actions;
  std::vector<float> obs = std::vector<float>(env->observation_size());
  Rollout r;
  Runner(std::uint64_t seed, std::uint64_t action_seed) : actions(action_seed) {
    env->seed(seed);
  }
  void reset() {
    env->reset(obs);
    r.observations.insert(r.observations.end(), obs.begin(), obs.end());
  }
  void step() {
    const auto res = env->step(random_action(actions), obs);
    r.observations.insert(r.observations.end(), obs.begin(), obs.end());
    r.rewards.push_back(res.reward);
  }
};

Rollout rollout(std::uint64_t seed, std::uint64_t action_seed, int steps) {
  Runner run(seed, action_seed);
  run.reset();
  for (int i = 0; i < steps; ++i) run.step();
  return run.r;
}

}  // namespace

TEST_CASE("sumo-2x2: 84 observations, 4 junction factors of 4 settings, persistence (2,3,3,2)") {
  auto env = make_sumo_task();
  SumoTask& task = sumo(*env);
  CHECK(env->name() == "SUMO-2x2");
  CHECK(env->observation_size() == 84);
  CHECK(env->max_episode_steps() == 1000);
  const auto& space = env->action_space();
  REQUIRE(space.num_factors() == 4);
  CHECK(space.discrete());
  CHECK(space.width() == 16);
  const std::vector<std::uint32_t> c{2, 3, 3, 2};
  for (std::uint32_t k = 0; k < 4; ++k) {
    CHECK(space.factors()[k].values == 4);
    CHECK(space.factors()[k].persistence == c[k]);
  }
  CHECK(space.period() == 6);
  // netgenerate names grid junctions column letter + row number, row 0 at the bottom.
  CHECK(task.junction_id(0) == "A1");
  CHECK(task.junction_id(1) == "B1");
  CHECK(task.junction_id(2) == "A0");
  CHECK(task.junction_id(3) == "B0");
  CHECK(std::filesystem::exists(task.work_dir() + "/grid.net.xml"));
  CHECK(std::filesystem::exists(task.work_dir() + "/grid.rou.xml"));
  std::vector<float> obs(84);
  CHECK_THROWS_AS(env->step(constant_action(1), obs), std::logic_error);
}

TEST_CASE("sumo-2x2: bad options are refused, the work directory goes with the task") {
  SumoTaskOptions o;
  o.arrival_probability = 0.0;
  CHECK_THROWS_AS(make_sumo_task(o), std::invalid_argument);
  o = {};
  o.lanes = 3;
  CHECK_THROWS_AS(make_sumo_task(o), std::invalid_argument);
  o = {};
  o.persistence[2] = 0;
  CHECK_THROWS_AS(make_sumo_task(o), std::invalid_argument);
  o = {};
  o.sumo_binary = "/nonexistent/sumo";
  CHECK_THROWS_AS(make_sumo_task(o), std::runtime_error);
  std::string dir;
  {
    auto env = make_sumo_task();
    dir = sumo(*env).work_dir();
    CHECK(std::filesystem::exists(dir));
  }
  CHECK_FALSE(std::filesystem::exists(dir));
}

TEST_CASE("sumo-2x2: observations in [0,1] with one-hot settings, reward = min_i min(1, 1/W_i)") {
  auto env = make_sumo_task();
  SumoTask& task = sumo(*env);
  env->seed(3);
  std::vector<float> obs(84);
  env->reset(obs);
  std::mt19937_64 rng(11);
  double lowest = 1.0;
  for (int t = 0; t < 400; ++t) {
    const auto res = env->step(random_action(rng), obs);
    CHECK(res.reward >= 0.0);
    CHECK(res.reward <= 1.0);
    CHECK_FALSE(res.terminal);
    double expected = 1.0;
    for (std::uint32_t k = 0; k < 4; ++k) {
      const double w = task.junction_waiting_time(k);
      expected = std::min(expected, w > 0.0 ? std::min(1.0, 1.0 / w) : 1.0);
      float hot = 0.0f;
      for (std::uint32_t s = 0; s < 4; ++s) hot += obs[k * kObs + s];
      CHECK(hot == 1.0f);
    }
    CHECK(res.reward == doctest::Approx(expected).epsilon(1e-12));
    for (float v : obs) REQUIRE((v >= 0.0f && v <= 1.0f));
    lowest = std::min(lowest, res.reward);
  }
  CHECK(lowest < 0.5);  // random lights make someone wait
  CHECK(task.simulation_time() == 400.0 * 3);  // 3 s per decision
}

TEST_CASE("sumo-2x2: the same seed gives the same rollout, another seed another") {
  const auto a = rollout(5, 17, 300);
  const auto b = rollout(5, 17, 300);
  const auto c = rollout(6, 17, 300);
  CHECK(a.observations == b.observations);
  CHECK(a.rewards == b.rewards);
  CHECK(a.observations != c.observations);
}

TEST_CASE("sumo-2x2: two instances interleaved step by step behave as each alone") {
  const auto alone_a = rollout(1, 100, 200);
  const auto alone_b = rollout(2, 200, 200);
  Runner a(1, 100), b(2, 200);
  a.reset();
  for (int t = 0; t < 200; ++t) {
    a.step();
    if (t == 50) b.reset();  // the second starts mid-episode of the first, as evaluation does
    if (t > 50) b.step();
    if (t > 50) b.step();
  }
  for (int t = 0; t < 50; ++t) b.step();
  // b took 2 * 149 + 50 = 348 steps; compare the first 200
  CHECK(a.r.observations == alone_a.observations);
  CHECK(a.r.rewards == alone_a.rewards);
  REQUIRE(b.r.rewards.size() >= 200);
  CHECK(std::vector<float>(b.r.observations.begin(), b.r.observations.begin() + 201 * 84) ==
        alone_b.observations);
  CHECK(std::vector<double>(b.r.rewards.begin(), b.r.rewards.begin() + 200) == alone_b.rewards);
}

TEST_CASE("sumo-2x2: the chosen setting is the next one-hot and, after the yellow, the signal") {
  SumoTaskOptions one_second;  // one decision per second: the yellow spans two decisions
  one_second.decision_seconds = 1;
  auto env = make_sumo_task(one_second);
  SumoTask& task = sumo(*env);
  std::vector<float> obs(84);
  env->reset(obs);
  for (std::uint32_t k = 0; k < 4; ++k) CHECK(obs[k * kObs + 1] == 1.0f);  // initial: NS green
  // Settings per junction differ, to catch a mixed-up factor order.
  const std::vector<std::uint32_t> settings{3, 2, 0, 1};
  std::vector<float> a(16, 0.0f);
  for (std::uint32_t k = 0; k < 4; ++k) a[4 * k + settings[k]] = 1.0f;
  env->step(a, obs);
  for (std::uint32_t k = 0; k < 4; ++k) {
    for (std::uint32_t s = 0; s < 4; ++s)
      CHECK(obs[k * kObs + s] == (s == settings[k] ? 1.0f : 0.0f));
    CHECK(obs[k * kObs + 4] == doctest::Approx(1.0 / 60.0));
    CHECK(task.light_setting(k) == settings[k]);
  }
  // NS green -> EW green and NS green -> all red go through yellow; -> both green does not.
  CHECK(task.signal_state(0).find('y') == std::string::npos);
  CHECK(task.signal_state(1).find('y') != std::string::npos);
  CHECK(task.signal_state(2).find('y') != std::string::npos);
  CHECK(task.signal_state(1).find_first_of("Gg") == std::string::npos);  // EW waits
  for (int t = 0; t < 2; ++t) env->step(a, obs);
  const auto count = [](const std::string& s, char c) { return std::count(s.begin(), s.end(), c); };
  CHECK(task.signal_state(0) == std::string(16, 'g'));
  CHECK(task.signal_state(2) == std::string(16, 'r'));
  // One green half: 8 links (4 per approach: right, 2 through, left), left turns yield ('g').
  for (std::uint32_t k : {1u, 3u}) {
    const auto& s = task.signal_state(k);
    CHECK(count(s, 'r') == 8);
    CHECK(count(s, 'G') == 6);
    CHECK(count(s, 'g') == 2);
  }
  CHECK(task.signal_state(1) != task.signal_state(3));  // EW vs NS
  CHECK(obs[4] == doctest::Approx(3.0 / 60.0));
}

TEST_CASE("sumo-2x2: all red fills the roads, reset restarts time with an empty network") {
  auto env = make_sumo_task();
  SumoTask& task = sumo(*env);
  env->seed(9);
  std::vector<float> obs(84);
  env->reset(obs);
  double reward = 1.0;
  for (int t = 0; t < 300; ++t) reward = env->step(constant_action(0), obs).reward;
  CHECK(task.vehicles_in_network() > 50);  // about 8 * 0.1 * 300 = 240 arrived, none left
  CHECK(reward < 0.01);
  float halting = 0.0f;
  for (std::uint32_t k = 0; k < 4; ++k)
    for (std::uint32_t i = 0; i < 8; ++i) halting += obs[k * kObs + 13 + i];
  CHECK(halting > 1.0f);
  env->reset(obs);
  CHECK(task.simulation_time() == 0.0);
  CHECK(task.vehicles_in_network() == 0);
  for (std::uint32_t k = 0; k < 4; ++k)
    for (std::uint32_t i = 4; i < kObs; ++i) CHECK(obs[k * kObs + i] == 0.0f);
  env->step(constant_action(1), obs);
  CHECK(task.simulation_time() == 3.0);
  CHECK(task.vehicles_in_network() <= 24);  // at most one arrival per road end and second
}

TEST_CASE("sumo-2x2: the decision interval and the yellow time reach SUMO") {
  // NS green -> EW green at junction 1 (top-right), NS green kept elsewhere.
  std::vector<float> a = constant_action(1);
  std::fill_n(a.begin() + 4, 4, 0.0f);
  a[4 + 2] = 1.0f;
  const auto count = [](const std::string& s, char c) { return std::count(s.begin(), s.end(), c); };
  for (std::uint32_t decision : {3u, 5u})
    for (std::uint32_t yellow : {0u, 2u, 4u}) {
      CAPTURE(decision);
      CAPTURE(yellow);
      SumoTaskOptions o;
      o.decision_seconds = decision;
      o.yellow_seconds = yellow;
      auto env = make_sumo_task(o);
      SumoTask& task = sumo(*env);
      std::vector<float> obs(84);
      env->reset(obs);
      env->step(a, obs);
      CHECK(task.simulation_time() == double(decision));
      CHECK(obs[kObs + 4] == doctest::Approx(decision / 60.0));  // elapsed: seconds, not steps
      // SUMO shows yellow in seconds 0 .. yellow-1 after the switch, then the new green.
      std::string shown = task.signal_in_sumo(1);
      CHECK(shown == task.signal_state(1));
      CHECK((count(shown, 'y') > 0) == (yellow >= decision));
      if (yellow < decision) CHECK(count(shown, 'G') + count(shown, 'g') == 8);
      env->step(a, obs);
      CHECK(task.simulation_time() == 2.0 * decision);
      shown = task.signal_in_sumo(1);
      CHECK(count(shown, 'y') == 0);
      CHECK(count(shown, 'G') + count(shown, 'g') == 8);
    }
}

TEST_CASE("sumo-2x2: a dead SUMO is an error naming its log, not the end of the process") {
  auto env = make_sumo_task();
  std::vector<float> obs(84);
  env->reset(obs);
  env->step(constant_action(1), obs);
  REQUIRE(sumo(*env).sumo_pid() > 0);
  REQUIRE(::kill(sumo(*env).sumo_pid(), SIGKILL) == 0);
  // The first write may still reach the socket; within a few steps one fails.
  CHECK_THROWS_WITH_AS(
      for (int t = 0; t < 5; ++t) env->step(constant_action(1), obs),
      doctest::Contains("sumo.log"), std::runtime_error);
  CHECK_THROWS_AS(env->reset(obs), std::runtime_error);
}

TEST_CASE("sumo-2x2: speed (reported, not asserted)") {
  // Both scenarios in one run, so that their ratio is measured under the same load.
  for (const auto scenario : {SumoScenario::paper, SumoScenario::sumo_rl}) {
    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    SumoTaskOptions options;
    options.scenario = scenario;
    auto env = make_sumo_task(options);
    const auto t1 = clock::now();
    std::vector<float> obs(84);
    std::mt19937_64 rng(1);
    double reset_s = 0.0;
    int steps = 0;
    const auto t2 = clock::now();
    for (int episode = 0; episode < 3; ++episode) {
      const auto r0 = clock::now();
      env->reset(obs);
      reset_s += std::chrono::duration<double>(clock::now() - r0).count();
      for (std::uint32_t t = 0; t < env->max_episode_steps(); ++t, ++steps)
        env->step(random_action(rng), obs);
    }
    const double total = std::chrono::duration<double>(clock::now() - t2).count();
    std::printf("sumo-2x2 (%s): construction %.3f s, reset %.2f ms, %.0f steps/s (random "
                "actions, incl. resets)\n",
                apsolve::apac::sumo_scenario_name(scenario),
                std::chrono::duration<double>(t1 - t0).count(), 1e3 * reset_s / 3,
                steps / total);
    CHECK(steps == 3000);
  }
}

#endif  // APSOLVE_WITH_SUMO_TASK
