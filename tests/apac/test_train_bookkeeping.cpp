// The trainer's bookkeeping (issue 19, items 2 and 5): a discrete policy executes exact
// one-hots (the relaxed variant does not), each evaluation logs the means of the gradient
// steps since the previous one, and a run checkpointed, stopped and resumed reproduces the
// uninterrupted run's evaluations exactly.
#include "apac_testing.hpp"

#include <filesystem>
#include <random>

#include "apsolve/apac/tasks.hpp"
#include "apsolve/apac/train.hpp"

using namespace apsolve::apac;

namespace {

// Two discrete factors (3 values, c = 1; 2 values, c = 2), 9-step episodes, noisy rewards and
// transitions, an occasional terminal step; records every action it is given.
class Toy final : public Env {
public:
  explicit Toy(std::shared_ptr<std::vector<std::vector<float>>> seen) : seen_(std::move(seen)) {}
  std::string name() const override { return "toy"; }
  std::uint32_t observation_size() const override { return 3; }
  const ActionSpace& action_space() const override { return space_; }
  std::uint32_t max_episode_steps() const override { return 9; }
  void seed(std::uint64_t seed) override { rng_.seed(seed); }
  void reset(std::span<float> obs) override {
    state_ = static_cast<int>(rng_() % 3);
    observe(obs);
  }
  StepResult step(std::span<const float> a, std::span<float> obs) override {
    seen_->emplace_back(a.begin(), a.end());
    const auto first = std::max_element(a.begin(), a.begin() + 3) - a.begin();
    const auto second = a[4] > a[3] ? 1 : 0;
    StepResult r;
    r.reward = (first == state_ ? 1.0 : 0.0) + 0.1 * std::uniform_real_distribution<>(0, 1)(rng_);
    state_ = static_cast<int>((state_ + second + rng_() % 2) % 3);
    r.terminal = state_ == 2 && rng_() % 5 == 0;
    observe(obs);
    return r;
  }

private:
  void observe(std::span<float> obs) const {
    std::fill(obs.begin(), obs.end(), 0.0f);
    obs[state_] = 1.0f;
  }
  std::shared_ptr<std::vector<std::vector<float>>> seen_;
  ActionSpace space_{{{"a", 3, 1}, {"b", 2, 2}}};
  std::mt19937_64 rng_{0};
  int state_ = 0;
};

TrainOptions small(Algorithm algorithm) {
  TrainOptions o;
  o.algorithm = algorithm;
  o.steps = 400;
  o.start_steps = 40;
  o.update_after = 40;
  o.batch_size = 16;
  o.eval_every = 120;
  o.eval_episodes = 2;
  o.seed = 5;
  o.agent.hidden = {16};
  return o;
}

bool exact_one_hot(const std::vector<float>& a, const ActionSpace& space) {
  for (std::uint32_t k = 0; k < space.num_factors(); ++k) {
    int ones = 0;
    for (std::uint32_t i = 0; i < space.slice_width(k); ++i) {
      const float v = a[space.offset(k) + i];
      if (v != 0.0f && v != 1.0f) return false;
      ones += v == 1.0f;
    }
    if (ones != 1) return false;
  }
  return true;
}

void check_same(const std::vector<EvaluationRecord>& a, const std::vector<EvaluationRecord>& b) {
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    CAPTURE(i);
    CHECK(a[i].step == b[i].step);
    CHECK(a[i].episodes == b[i].episodes);
    CHECK(a[i].return_mean == b[i].return_mean);
    CHECK(a[i].discounted_mean == b[i].discounted_mean);
    CHECK(a[i].train_return == b[i].train_return);
    CHECK(a[i].critic_loss == b[i].critic_loss);
    CHECK(a[i].actor_loss == b[i].actor_loss);
    CHECK(a[i].alpha == b[i].alpha);
    CHECK(a[i].log_prob == b[i].log_prob);
    CHECK(a[i].updates == b[i].updates);
    CHECK(a[i].switch_rates == b[i].switch_rates);
  }
}

// Runs `o` uninterrupted, then stopped at its first checkpoint and resumed; the two agree.
void check_resume(const EnvFactory& factory, TrainOptions o, const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("apac-resume-" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  o.checkpoint = (dir / "whole.ckpt").string();
  const auto whole = train(factory, o);
  CHECK(std::filesystem::exists(o.checkpoint));

  o.checkpoint = (dir / "parts.ckpt").string();
  std::atomic<bool> stop{false};
  std::uint64_t stopped_at = 0;
  TrainCallbacks first;
  first.stop = &stop;
  first.on_checkpoint = [&](std::uint64_t step) {
    stopped_at = step;
    stop = true;
  };
  const auto part = train(factory, o, first);
  REQUIRE(part.interrupted);
  CHECK(stopped_at >= o.eval_every);  // the first episode boundary after the first evaluation
  CHECK(stopped_at < 2 * o.eval_every);
  CHECK(part.steps == stopped_at);
  REQUIRE(part.evaluations.size() == 1);

  std::vector<EvaluationRecord> seen;
  TrainCallbacks second;
  second.on_evaluation = [&](const EvaluationRecord& e) { seen.push_back(e); };
  const auto rest = train(factory, o, second);
  CHECK_FALSE(rest.interrupted);
  check_same(rest.evaluations, whole.evaluations);
  check_same(seen, whole.evaluations);  // the restored one first, then the new ones

  // Another run's checkpoint is refused.
  o.seed += 1;
  CHECK_THROWS_AS(train(factory, o), std::invalid_argument);
  std::filesystem::remove_all(dir);
}

}  // namespace

TEST_SUITE("train_bookkeeping") {
  TEST_CASE("one-hot and straight-through: every executed action is an exact one-hot, relaxed: not") {
    for (auto policy : {DiscretePolicy::one_hot, DiscretePolicy::straight_through, DiscretePolicy::relaxed}) {
      CAPTURE(to_string(policy));
      auto seen = std::make_shared<std::vector<std::vector<float>>>();
      auto o = small(Algorithm::ap_ac);
      o.agent.discrete_policy = policy;
      train([seen] { return std::make_unique<Toy>(seen); }, o);
      const ActionSpace space({{"a", 3, 1}, {"b", 2, 2}});
      std::size_t one_hots = 0;
      for (const auto& a : *seen) one_hots += exact_one_hot(a, space);
      REQUIRE(seen->size() > o.steps);  // training and evaluation steps
      if (policy != DiscretePolicy::relaxed) CHECK(one_hots == seen->size());
      else CHECK(one_hots < seen->size() - o.start_steps);  // the relaxed samples are soft
    }
  }

  TEST_CASE("evaluations log the means of the gradient steps since the previous one") {
    auto seen = std::make_shared<std::vector<std::vector<float>>>();
    auto o = small(Algorithm::sac_l_compact);
    std::vector<UpdateStats> updates;
    std::vector<std::size_t> at_eval;
    TrainCallbacks cb;
    cb.on_update = [&](const UpdateStats& s) { updates.push_back(s); };
    cb.on_evaluation = [&](const EvaluationRecord&) { at_eval.push_back(updates.size()); };
    const auto r = train([seen] { return std::make_unique<Toy>(seen); }, o, cb);
    REQUIRE(r.evaluations.size() == 4);  // 120, 240, 360, 400
    std::size_t from = 0;
    for (std::size_t i = 0; i < 4; ++i) {
      CAPTURE(i);
      const auto n = at_eval[i] - from;
      double critic = 0.0, actor = 0.0, alpha = 0.0, logp = 0.0;
      for (std::size_t j = from; j < at_eval[i]; ++j) {
        critic += updates[j].critic_loss / n;
        actor += updates[j].actor_loss / n;
        alpha += updates[j].alpha / n;
        logp += updates[j].log_prob / n;
      }
      CHECK(r.evaluations[i].updates == n);
      CHECK(r.evaluations[i].critic_loss == doctest::Approx(critic).epsilon(1e-12));
      CHECK(r.evaluations[i].actor_loss == doctest::Approx(actor).epsilon(1e-12));
      CHECK(r.evaluations[i].alpha == doctest::Approx(alpha).epsilon(1e-12));
      CHECK(r.evaluations[i].log_prob == doctest::Approx(logp).epsilon(1e-12));
      // Not the last minibatch's: the losses vary within an interval.
      CHECK(r.evaluations[i].critic_loss != updates[at_eval[i] - 1].critic_loss);
      REQUIRE(r.evaluations[i].switch_rates.size() == 2);
      for (double s : r.evaluations[i].switch_rates) CHECK((s >= 0.0 && s <= 1.0));
      from = at_eval[i];
    }
    CHECK(r.evaluations[0].updates == 120 - o.update_after + 1);
  }

  TEST_CASE("a resumed run reproduces the uninterrupted run exactly") {
    auto seen = std::make_shared<std::vector<std::vector<float>>>();
    const EnvFactory toy = [seen] { return std::make_unique<Toy>(seen); };
    for (auto algorithm : {Algorithm::ap_ac, Algorithm::sac, Algorithm::sac_l}) {
      CAPTURE(to_string(algorithm));
      check_resume(toy, small(algorithm), "toy-" + to_string(algorithm));
    }
    auto o = small(Algorithm::ap_ac);  // continuous, tuned alpha, terminal falls
    o.steps = 300;
    o.eval_every = 100;
    o.agent.entropy_scope = EntropyScope::free;
    check_resume(task_factory("hopper"), o, "hopper");
  }
}
