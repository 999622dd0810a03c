// The authors' settings as options (docs/apac.md, "Settings"), and saved policies: the softplus
// standard deviation and SAC v1's value-network target by hand; a saved actor replayed on the
// evaluation's seeds gives that evaluation's returns, twice the same; checkpoints at their own
// interval, with and without the replay buffer.
#include "apac_testing.hpp"

#include <atomic>
#include <filesystem>

#include <fmt/format.h>

#include "apsolve/apac/policy.hpp"
#include "apsolve/apac/tasks.hpp"
#include "apsolve/apac/train.hpp"

using namespace apsolve::apac;
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) {
  const auto dir = fs::temp_directory_path() / ("apac-authors-" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TrainOptions short_run(std::uint64_t steps) {
  TrainOptions o;
  o.steps = steps;
  o.start_steps = 60;
  o.update_after = 60;
  o.batch_size = 16;
  o.eval_every = steps / 2;
  o.eval_episodes = 3;
  o.seed = 3;
  o.agent.hidden = {16};
  return o;
}

}  // namespace

TEST_SUITE("apac: authors_settings") {
  TEST_CASE("softplus: the Gaussian's std is softplus of the actor's second output") {
    const ActionSpace space({{"a", 0, 1}, {"b", 0, 2}});
    AgentOptions options;
    options.hidden = {4};
    options.std = StdParameterisation::softplus;
    Agent agent(space, layout_for(Algorithm::sac_ap_env, space, 3), options);
    const std::vector<float> raw{-3.0f, 0.5f};  // the std outputs; the means are 0
    {
      torch::NoGradGuard guard;
      for (auto& p : agent.actor()->parameters()) p.zero_();
      agent.actor()->head->bias[2] = raw[0];
      agent.actor()->head->bias[3] = raw[1];
    }
    const auto features = torch::randn({5, 3}), previous = torch::zeros({5, 2});
    torch::manual_seed(11);
    const auto sample = agent.sample_policy(features, previous);
    torch::manual_seed(11);
    const auto eps = torch::randn({5, 1, 2});
    const auto log_std = torch::log(torch::log1p(torch::exp(torch::tensor(raw)))).view({1, 1, 2});
    const auto u = torch::exp(log_std) * eps;
    CHECK(torch::allclose(sample.action, torch::tanh(u), 1e-6, 1e-6));
    CHECK(torch::allclose(sample.log_prob,
                          squashed_gaussian_log_prob(torch::zeros_like(u), log_std.expand_as(u), u),
                          1e-5, 1e-5));
    // exp-clamp on the same outputs: std = exp(raw), a different policy.
    AgentOptions clamp = options;
    clamp.std = StdParameterisation::exp_clamp;
    Agent other(space, layout_for(Algorithm::sac_ap_env, space, 3), clamp);
    {
      torch::NoGradGuard guard;
      auto src = agent.actor()->parameters();
      auto dst = other.actor()->parameters();
      for (std::size_t i = 0; i < src.size(); ++i) dst[i].copy_(src[i]);
    }
    torch::manual_seed(11);
    CHECK(torch::allclose(other.sample_policy(features, previous).action,
                          torch::tanh(torch::exp(torch::tensor(raw)).view({1, 1, 2}) * eps), 1e-6, 1e-6));
  }

  TEST_CASE("sac-v1: the Q target bootstraps through the value network") {
    torch::manual_seed(4);
    const ActionSpace space({{"a", 0, 1}, {"b", 0, 2}});
    AgentOptions options;
    options.hidden = {5};
    options.gamma = 0.9;
    options.critic = CriticKind::sac_v1;
    for (auto algorithm : {Algorithm::sac, Algorithm::sac_l}) {
      CAPTURE(to_string(algorithm));
      const auto layout = layout_for(algorithm, space, 3);
      Agent agent(space, layout, options);
      Batch b;
      b.features = torch::randn({6, layout.feature_size});
      b.next_features = torch::randn({6, layout.feature_size});
      b.action = torch::rand({6, 2}) * 2 - 1;
      b.reward = torch::randn({6, 1});
      b.not_terminal = torch::ones({6, 1});
      b.not_terminal[2][0] = 0.0f;
      // The target network starts as a copy of V.
      const auto y = agent.critic_targets(b, Sample{});
      torch::Tensor v;
      {
        torch::NoGradGuard guard;
        v = agent.value()->forward(b.next_features).squeeze(2);
      }
      CHECK(torch::allclose(y, b.reward + 0.9 * b.not_terminal * v, 1e-6, 1e-6));
      CHECK(y[2][0].item<float>() == doctest::Approx(b.reward[2][0].item<float>()));
      // One update moves V.
      const auto before = agent.value()->parameters()[0].clone();
      agent.update(b);
      CHECK_FALSE(torch::equal(before, agent.value()->parameters()[0]));
    }
    CHECK_THROWS_AS(Agent(space, layout_for(Algorithm::ap_ac, space, 3), options), std::invalid_argument);
  }

  TEST_CASE("time-limit ends are stored as terminal only with time_limit_terminal") {
    // figure1-slippery never ends by itself: every episode ends at its limit of H steps.
    const auto factory = task_factory(std::string(APSOLVE_SOURCE_DIR) + "/models/figure1-slippery.json");
    const auto limit = factory()->max_episode_steps();
    for (bool terminal : {false, true}) {
      CAPTURE(terminal);
      auto o = short_run(2 * limit + 7);
      o.time_limit_terminal = terminal;
      std::uint64_t stored = 0, ends = 0, marked = 0;
      TrainCallbacks cb;
      cb.on_store = [&](bool stored_terminal, bool time_limit) {
        ++stored;
        ends += time_limit;
        marked += stored_terminal;
        CHECK(time_limit == (stored % limit == 0));
        CHECK(stored_terminal == (terminal && time_limit));
      };
      train(factory, o, cb);
      CHECK(stored == 2 * limit + 7);
      CHECK(ends == 2);
      CHECK(marked == (terminal ? 2u : 0u));
    }
  }

  TEST_CASE("a saved actor replays its evaluation's returns") {
    const std::string figure1 = std::string(APSOLVE_SOURCE_DIR) + "/models/figure1-slippery.json";
    for (const auto& [task, steps] : {std::pair{std::string("hopper"), 300}, std::pair{figure1, 400}}) {
      CAPTURE(task);
      const auto dir = fresh_dir(fs::path(task).stem().string());
      const auto factory = task_factory(task);
      auto o = short_run(static_cast<std::uint64_t>(steps));
      o.agent.std = StdParameterisation::softplus;
      o.policy = (dir / "run.policy").string();
      o.policy_each_evaluation = true;
      const auto run = train(factory, o);
      REQUIRE(run.evaluations.size() == 2);
      REQUIRE(fs::exists(o.policy));
      CHECK(fs::exists(dir / fmt::format("run-step{}.policy", steps / 2)));
      CHECK(fs::exists(dir / fmt::format("run-step{}.policy", steps)));

      PersistentEnv env(factory(), 0);
      const auto loaded = load_policy(o.policy, env.action_space(), env.observation_size());
      CHECK(loaded.info.seed == o.seed);
      CHECK(loaded.info.evaluation == 1);
      CHECK(loaded.info.step == static_cast<std::uint64_t>(steps));
      const double gamma = env.discount();
      env.seed(evaluation_seed(o.seed, loaded.info.evaluation));
      const auto replayed = evaluate(*loaded.agent, env, o.eval_episodes, gamma);
      const auto& last = run.evaluations.back();
      CHECK(replayed.return_mean == last.return_mean);
      CHECK(replayed.discounted_mean == last.discounted_mean);
      CHECK(replayed.episode_returns == last.episode_returns);
      // The same seed again: the same returns, and the trajectory the observer sees adds up.
      env.seed(evaluation_seed(o.seed, loaded.info.evaluation));
      double first_return = 0.0;
      std::uint32_t first_steps = 0;
      const auto again = evaluate(*loaded.agent, env, o.eval_episodes, gamma,
                                  [&](std::uint32_t ep, std::uint32_t t, std::span<const float> obs,
                                      std::span<const float> applied, double reward, bool) {
                                    CHECK(obs.size() == env.observation_size());
                                    CHECK(applied.size() == env.action_space().width());
                                    if (ep != 0) return;
                                    CHECK(t == first_steps);
                                    first_return += reward;
                                    ++first_steps;
                                  });
      CHECK(again.episode_returns == replayed.episode_returns);
      CHECK(first_return == doctest::Approx(again.episode_returns[0]).epsilon(1e-12));
      CHECK(first_steps == again.episode_steps[0]);
      // Another persistence vector is another task: refused.
      std::vector<std::uint32_t> c;
      for (const auto& f : env.action_space().factors()) c.push_back(f.persistence + 1);
      auto other = with_persistence(factory, c)();
      CHECK_THROWS_AS(load_policy(o.policy, other->action_space(), other->observation_size()),
                      std::invalid_argument);
      fs::remove_all(dir);
    }
  }

  TEST_CASE("checkpoints at their own interval, with or without the replay buffer") {
    const auto dir = fresh_dir("checkpoint");
    const auto factory = task_factory("hopper");
    std::uintmax_t sizes[2] = {0, 0};
    for (int with_buffer = 0; with_buffer < 2; ++with_buffer) {
      auto o = short_run(400);
      o.checkpoint_every = 70;
      o.checkpoint_buffer = with_buffer == 1;
      o.checkpoint = (dir / fmt::format("run{}.ckpt", with_buffer)).string();
      std::atomic<bool> stop{false};
      std::uint64_t stopped_at = 0;
      TrainCallbacks cb;
      cb.stop = &stop;
      cb.on_checkpoint = [&](std::uint64_t step) {
        stopped_at = step;
        stop = true;
      };
      const auto part = train(factory, o, cb);
      REQUIRE(part.interrupted);
      CHECK(stopped_at >= 70);
      CHECK(stopped_at < o.eval_every);  // before the first evaluation: the interval is its own
      CHECK(part.evaluations.empty());
      sizes[with_buffer] = fs::file_size(o.checkpoint);
      const auto rest = train(factory, o);
      CHECK_FALSE(rest.interrupted);
      CHECK(rest.steps == 400);
      CHECK(rest.evaluations.size() == 2);
    }
    // Hopper's 70+ transitions of 11 + 11 + 3 + 2 floats are at least 7 kB.
    CHECK(sizes[1] > sizes[0] + 7000);
    fs::remove_all(dir);
  }
}
