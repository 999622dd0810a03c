// EntropyScope::free (issue 19, item 3): AP-AC's entropy term and tuned alpha count only the
// factors Gamma lets change at phase t; the target is -(free dimensions at t) and the
// discarded factors' log-probabilities contribute nothing. EntropyScope::all is the paper's.
#include "apac_testing.hpp"

#include "apsolve/apac/agent.hpp"

using namespace apsolve::apac;

namespace {

// Factor k is free at t iff t mod c_k == 0 (Eq. 4), computed here without the Schedule.
bool free_at(const ActionSpace& space, std::uint32_t k, std::int64_t t) {
  return t % space.factors()[k].persistence == 0;
}

}  // namespace

TEST_SUITE("entropy_scope") {
  TEST_CASE("alpha target is -(free dimensions at t), with scope all -dim(A) at every t") {
    const ActionSpace space({{"thigh", 0, 4}, {"leg", 0, 2}, {"foot", 0, 1}});  // L = 4
    AgentOptions options;
    options.hidden = {4};
    options.entropy_scope = EntropyScope::free;
    Agent masked(space, layout_for(Algorithm::ap_ac, space, 3), options);
    REQUIRE(masked.target_entropy().size(0) == 4);
    for (std::int64_t t = 0; t < 4; ++t) {
      double free_dims = 0.0;
      for (std::uint32_t k = 0; k < 3; ++k) free_dims += free_at(space, k, t) ? 1.0 : 0.0;
      CAPTURE(t);
      CHECK(masked.target_entropy()[t].item<double>() == -free_dims);
    }
    // Spelled out: t = 0 frees all three, t = 1 and 3 only the foot, t = 2 leg and foot.
    CHECK(torch::equal(masked.target_entropy(), torch::tensor({-3.0f, -1.0f, -2.0f, -1.0f})));
    options.entropy_scope = EntropyScope::all;
    Agent paper(space, layout_for(Algorithm::ap_ac, space, 3), options);
    CHECK(torch::equal(paper.target_entropy(), torch::full({4}, -3.0f)));
    // The baselines have one head and no phase: scope free changes nothing for them.
    options.entropy_scope = EntropyScope::free;
    Agent sac(space, layout_for(Algorithm::sac_ap_env, space, 3), options);
    CHECK(torch::equal(sac.target_entropy(), torch::full({1}, -3.0f)));
  }

  TEST_CASE("the discarded factors contribute nothing to the entropy term") {
    torch::manual_seed(2);
    const ActionSpace space({{"x", 3, 2}, {"y", 2, 3}, {"z", 4, 1}});  // L = 6, discrete
    AgentOptions options;
    options.hidden = {4};
    options.entropy_scope = EntropyScope::free;
    Agent agent(space, layout_for(Algorithm::ap_ac, space, 5), options);
    const std::int64_t B = 3, H = 6, K = 3;
    Sample s{torch::zeros({B, H, 9}), torch::Tensor(), torch::randn({B, H, K}), {}};
    s.log_prob = s.factor_log_prob.sum(-1);
    auto lp = agent.entropy_log_prob(s, agent.factor_masks());
    auto lp_next = agent.entropy_log_prob(s, agent.next_factor_masks());
    // Changing every discarded entry leaves the term as it was.
    Sample changed = s;
    changed.factor_log_prob = s.factor_log_prob.clone();
    for (std::int64_t t = 0; t < H; ++t)
      for (std::uint32_t k = 0; k < K; ++k)
        if (!free_at(space, k, t))
          for (std::int64_t b = 0; b < B; ++b) changed.factor_log_prob[b][t][k] = 1e6f;
    CHECK(torch::equal(agent.entropy_log_prob(changed, agent.factor_masks()), lp));
    for (std::int64_t b = 0; b < B; ++b)
      for (std::int64_t t = 0; t < H; ++t) {
        double now = 0.0, next = 0.0;
        for (std::uint32_t k = 0; k < K; ++k) {
          const double v = s.factor_log_prob[b][t][k].item<double>();
          if (free_at(space, k, t)) now += v;
          if (free_at(space, k, (t + 1) % H)) next += v;
        }
        CHECK(lp[b][t].item<double>() == doctest::Approx(now).epsilon(1e-6));
        CHECK(lp_next[b][t].item<double>() == doctest::Approx(next).epsilon(1e-6));
      }
    // The paper's scope sums every factor.
    options.entropy_scope = EntropyScope::all;
    Agent paper(space, layout_for(Algorithm::ap_ac, space, 5), options);
    CHECK(torch::equal(paper.entropy_log_prob(s, paper.factor_masks()), s.log_prob));
  }

  TEST_CASE("a masked update drives alpha by the free factors only") {
    // One factor of c = 1 and one of c = 2: at t = 1 the second is discarded. With scope free
    // the alpha loss's gradient is -mean_{b,t}(logp_free(b,t) - free dims(t)); recompute it.
    torch::manual_seed(8);
    const ActionSpace space({{"fast", 0, 1}, {"slow", 0, 2}});
    AgentOptions options;
    options.hidden = {6};
    options.entropy_scope = EntropyScope::free;
    options.initial_log_alpha = std::log(0.5);
    Agent agent(space, layout_for(Algorithm::ap_ac, space, 2), options);
    Batch b;
    b.features = torch::randn({8, 2});
    b.next_features = torch::randn({8, 2});
    b.action = torch::rand({8, 2}) * 2 - 1;
    b.reward = torch::randn({8, 1});
    b.not_terminal = torch::ones({8, 1});
    const auto stats = agent.update(b);
    // stats.log_prob is the mean over rows of the masked term; alpha moved against it:
    // Adam's first step is -lr * sign(grad), grad = -(mean logp + mean target).
    const double mean_target = (-2.0 + -1.0) / 2.0;
    const double grad = -(stats.log_prob + mean_target);
    const double moved = std::log(agent.alpha()) - std::log(0.5);
    CHECK(std::abs(moved) == doctest::Approx(3e-4).epsilon(1e-3));
    CHECK((moved < 0) == (grad > 0));
  }
}
