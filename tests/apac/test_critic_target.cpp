// y_t of Eq. 9 against a direct computation, one sample and one head at a time, on tiny
// networks; and every replay sample trains every head (Section 4's sample reuse).
#include "apac_testing.hpp"

#include "apsolve/apac/agent.hpp"
#include "apsolve/apac/persistence.hpp"

using namespace apsolve::apac;

namespace {

Batch random_batch(std::int64_t B, std::int64_t O, const ActionSpace& space) {
  Batch b;
  b.features = torch::randn({B, O});
  b.next_features = torch::randn({B, O});
  b.action = space.discrete() ? torch::zeros({B, space.width()}) : torch::rand({B, space.width()}) * 2 - 1;
  if (space.discrete())
    for (std::int64_t i = 0; i < B; ++i)
      for (std::uint32_t k = 0; k < space.num_factors(); ++k)
        b.action[i][space.offset(k) + (i + k) % space.slice_width(k)] = 1.0f;
  b.reward = torch::randn({B, 1});
  b.not_terminal = torch::ones({B, 1});
  b.not_terminal[1][0] = 0.0f;  // one terminal sample: no bootstrap
  return b;
}

std::vector<float> row(const torch::Tensor& t) {
  auto c = t.contiguous();
  return {c.data_ptr<float>(), c.data_ptr<float>() + c.numel()};
}

void check_targets(const ActionSpace& space, Algorithm algorithm,
                   EntropyScope scope = EntropyScope::all) {
  torch::manual_seed(17);
  const std::int64_t O = 3, B = 4;
  AgentOptions options;
  options.hidden = {5, 4};
  options.gamma = 0.9;
  options.alpha = 0.2;
  options.entropy_scope = scope;
  const auto layout = layout_for(algorithm, space, O);
  Agent agent(space, layout, options);
  auto batch = random_batch(B, layout.feature_size, space);
  Sample next = agent.sample_policy(batch.next_features, batch.action);
  auto y = agent.critic_targets(batch, next);
  const std::int64_t H = layout.heads;
  REQUIRE(y.sizes() == torch::IntArrayRef({B, H}));
  torch::NoGradGuard guard;
  for (std::int64_t b = 0; b < B; ++b)
    for (std::int64_t t = 0; t < H; ++t) {
      const std::int64_t n = (t + 1) % H;  // the next phase's head
      auto a_next = row(next.action[b][n]);
      auto prev = row(batch.action[b]);
      std::vector<float> projected(space.width());
      if (algorithm == Algorithm::ap_ac)
        project_action(space, static_cast<std::uint32_t>(n), prev, a_next, projected);
      else
        projected = a_next;  // the baselines never project
      auto x = torch::cat({batch.next_features[b], torch::tensor(projected)}).unsqueeze(0);
      // The entropy term: every factor, or (AP-AC, scope free) those free at phase n, where
      // factor k is free iff n mod c_k == 0.
      double logp = 0.0;
      for (std::uint32_t k = 0; k < space.num_factors(); ++k)
        if (scope == EntropyScope::all || algorithm != Algorithm::ap_ac ||
            n % space.factors()[k].persistence == 0)
          logp += next.factor_log_prob[b][n][k].item<double>();
      const double q1 = agent.target(0)->forward(x)[0][n][0].item<double>();
      const double q2 = agent.target(1)->forward(x)[0][n][0].item<double>();
      const double expected = batch.reward[b][0].item<double>() +
                              0.9 * batch.not_terminal[b][0].item<double>() *
                                  (std::min(q1, q2) - 0.2 * logp);
      CHECK(y[b][t].item<double>() == doctest::Approx(expected).epsilon(1e-5));
    }
}

}  // namespace

TEST_SUITE("critic_target") {
  TEST_CASE("Eq. 9's y_t through head (t+1) mod L and Gamma_{t+1,a}, every algorithm") {
    const ActionSpace continuous({{"thigh", 0, 4}, {"leg", 0, 2}, {"foot", 0, 1}});
    const ActionSpace discrete({{"x", 2, 2}, {"y", 3, 3}});
    for (auto algorithm : all_algorithms()) {
      CAPTURE(to_string(algorithm));
      for (auto scope : {EntropyScope::all, EntropyScope::free}) {
        CAPTURE(to_string(scope));
        check_targets(continuous, algorithm, scope);
        check_targets(discrete, algorithm, scope);
      }
    }
  }

  TEST_CASE("one update moves every head of both critics and of the actor") {
    torch::manual_seed(3);
    const ActionSpace space({{"thigh", 0, 4}, {"leg", 0, 2}, {"foot", 0, 1}});
    AgentOptions options;
    options.hidden = {8};
    Agent agent(space, layout_for(Algorithm::ap_ac, space, 3), options);
    REQUIRE(agent.layout().heads == 4);
    auto before_q = agent.critic(0)->head->weight.clone().view({4, -1});
    auto before_pi = agent.actor()->head->weight.clone().view({4, -1});
    auto batch = random_batch(16, 3, space);
    agent.update(batch);
    auto after_q = agent.critic(0)->head->weight.view({4, -1});
    auto after_pi = agent.actor()->head->weight.view({4, -1});
    for (int t = 0; t < 4; ++t) {
      CAPTURE(t);
      CHECK((after_q[t] - before_q[t]).abs().max().item<double>() > 0.0);
      CHECK((after_pi[t] - before_pi[t]).abs().max().item<double>() > 0.0);
    }
    // Soft target update: target = tau * critic + (1 - tau) * old target (old target = critic).
    auto target_w = agent.target(0)->head->weight.view({4, -1});
    auto expected = 0.005 * after_q + 0.995 * before_q;
    CHECK(torch::allclose(target_w, expected, 1e-6, 1e-7));
  }

  TEST_CASE("layouts: heads and inputs of Section 6's algorithms") {
    const ActionSpace space({{"a", 0, 4}, {"b", 0, 2}, {"c", 0, 1}});  // L = 4, W = 3
    CHECK(layout_for(Algorithm::ap_ac, space, 11).heads == 4);
    CHECK(layout_for(Algorithm::ap_ac, space, 11).previous_action_input);
    CHECK(layout_for(Algorithm::sac, space, 11).heads == 1);
    CHECK_FALSE(layout_for(Algorithm::sac, space, 11).persistent_training);
    CHECK(layout_for(Algorithm::sac_ap_env, space, 11).feature_size == 11);
    CHECK(layout_for(Algorithm::sac_l, space, 11).feature_size == 11 + 4 * 3 + 4);
    CHECK(layout_for(Algorithm::sac_l_compact, space, 11).feature_size == 11 + 3 + 4);
    CHECK(parse_algorithm("sac-l-compact") == Algorithm::sac_l_compact);
    CHECK_THROWS_AS(parse_algorithm("ppo"), std::invalid_argument);
  }
}
