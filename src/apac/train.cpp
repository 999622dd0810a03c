#include "apsolve/apac/train.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include <fmt/format.h>

#include "apsolve/apac/policy.hpp"
#include "checkpoint.hpp"

namespace apsolve::apac {
namespace {

// splitmix64 of a and b: the seed of training episode b or evaluation b of run a.
std::uint64_t derived_seed(std::uint64_t a, std::uint64_t b) {
  std::uint64_t z = a * 0x9e3779b97f4a7c15ull + b + 0x632be59bd9b4e019ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

torch::Tensor stored(const std::vector<float>& v, std::uint64_t rows, std::uint32_t width) {
  return torch::from_blob(const_cast<float*>(v.data()),
                          {static_cast<std::int64_t>(rows), static_cast<std::int64_t>(width)})
      .clone();
}

void restore(std::vector<float>& v, const torch::Tensor& t) {
  auto c = t.contiguous();
  if (static_cast<std::size_t>(c.numel()) > v.size())
    throw std::invalid_argument("replay buffer checkpoint larger than the buffer");
  std::copy_n(c.data_ptr<float>(), c.numel(), v.begin());
}

// STEM.policy -> STEM-stepN.policy (any other name: NAME-stepN).
std::string step_policy_path(const std::string& path, std::uint64_t step) {
  const std::string ext = ".policy";
  const bool has = path.size() > ext.size() && path.ends_with(ext);
  return fmt::format("{}-step{}{}", has ? path.substr(0, path.size() - ext.size()) : path, step,
                     has ? ext : "");
}

}  // namespace

std::uint64_t evaluation_seed(std::uint64_t run_seed, std::uint64_t index) {
  return derived_seed(run_seed + 7919, index);
}

FeatureBuilder::FeatureBuilder(const AgentLayout& layout, const ActionSpace& space,
                               std::uint32_t obs_size)
    : algorithm_(layout.algorithm), obs_size_(obs_size), width_(space.width()),
      period_(space.period()), size_(static_cast<std::uint32_t>(layout.feature_size)),
      history_(std::size_t{period_} * width_, 0.0f) {}

void FeatureBuilder::reset(std::span<const float> applied) {
  for (std::uint32_t i = 0; i < period_; ++i)
    std::copy(applied.begin(), applied.end(), history_.begin() + std::size_t{i} * width_);
  newest_ = 0;
}

void FeatureBuilder::push(std::span<const float> applied) {
  newest_ = (newest_ + 1) % period_;
  std::copy(applied.begin(), applied.end(), history_.begin() + std::size_t{newest_} * width_);
}

void FeatureBuilder::build(std::span<const float> observation, std::uint32_t phase,
                           std::span<float> out) const {
  std::copy(observation.begin(), observation.end(), out.begin());
  if (algorithm_ != Algorithm::sac_l && algorithm_ != Algorithm::sac_l_compact) return;
  auto it = out.begin() + obs_size_;
  const std::uint32_t kept = algorithm_ == Algorithm::sac_l ? period_ : 1;
  for (std::uint32_t i = 0; i < kept; ++i) {  // most recent first
    const auto slot = (newest_ + period_ - i) % period_;
    it = std::copy_n(history_.begin() + std::size_t{slot} * width_, width_, it);
  }
  std::fill_n(it, period_, 0.0f);
  it[phase % period_] = 1.0f;
}

ReplayBuffer::ReplayBuffer(std::uint64_t capacity, std::uint32_t feature_size, std::uint32_t width)
    : capacity_(capacity), feature_size_(feature_size), width_(width) {
  if (capacity == 0) throw std::invalid_argument("replay buffer: capacity 0");
  features_.resize(capacity * feature_size);
  next_features_.resize(capacity * feature_size);
  actions_.resize(capacity * width);
  rewards_.resize(capacity);
  not_terminal_.resize(capacity);
}

void ReplayBuffer::add(std::span<const float> features, std::span<const float> action,
                       double reward, std::span<const float> next_features, bool terminal) {
  std::copy(features.begin(), features.end(), features_.begin() + next_ * feature_size_);
  std::copy(next_features.begin(), next_features.end(),
            next_features_.begin() + next_ * feature_size_);
  std::copy(action.begin(), action.end(), actions_.begin() + next_ * width_);
  rewards_[next_] = static_cast<float>(reward);
  not_terminal_[next_] = terminal ? 0.0f : 1.0f;
  next_ = (next_ + 1) % capacity_;
  size_ = std::min(size_ + 1, capacity_);
}

Batch ReplayBuffer::sample(std::int64_t n, std::mt19937_64& rng) const {
  Batch b;
  b.features = torch::empty({n, feature_size_});
  b.next_features = torch::empty({n, feature_size_});
  b.action = torch::empty({n, width_});
  b.reward = torch::empty({n, 1});
  b.not_terminal = torch::empty({n, 1});
  float *f = b.features.data_ptr<float>(), *nf = b.next_features.data_ptr<float>(),
        *a = b.action.data_ptr<float>(), *r = b.reward.data_ptr<float>(),
        *nt = b.not_terminal.data_ptr<float>();
  std::uniform_int_distribution<std::uint64_t> pick(0, size_ - 1);
  for (std::int64_t i = 0; i < n; ++i) {
    const auto j = pick(rng);
    std::copy_n(features_.begin() + j * feature_size_, feature_size_, f + i * feature_size_);
    std::copy_n(next_features_.begin() + j * feature_size_, feature_size_, nf + i * feature_size_);
    std::copy_n(actions_.begin() + j * width_, width_, a + i * width_);
    r[i] = rewards_[j];
    nt[i] = not_terminal_[j];
  }
  return b;
}

void ReplayBuffer::save(torch::serialize::OutputArchive& archive) const {
  archive.write("shape", torch::tensor({static_cast<std::int64_t>(capacity_),
                                        static_cast<std::int64_t>(feature_size_),
                                        static_cast<std::int64_t>(width_),
                                        static_cast<std::int64_t>(size_),
                                        static_cast<std::int64_t>(next_)}));
  archive.write("features", stored(features_, size_, feature_size_));
  archive.write("next_features", stored(next_features_, size_, feature_size_));
  archive.write("actions", stored(actions_, size_, width_));
  archive.write("rewards", stored(rewards_, size_, 1));
  archive.write("not_terminal", stored(not_terminal_, size_, 1));
}

void ReplayBuffer::load(torch::serialize::InputArchive& archive) {
  // A fresh tensor per read: reading into a defined one keeps its dtype.
  const auto read = [&](const char* name) {
    torch::Tensor t;
    archive.read(name, t);
    return t;
  };
  const auto shape = read("shape");
  if (shape[0].item<std::int64_t>() != static_cast<std::int64_t>(capacity_) ||
      shape[1].item<std::int64_t>() != feature_size_ || shape[2].item<std::int64_t>() != width_)
    throw std::invalid_argument(fmt::format(
        "replay buffer checkpoint of capacity {}, features {}, width {}; expected {}, {}, {}",
        shape[0].item<std::int64_t>(), shape[1].item<std::int64_t>(),
        shape[2].item<std::int64_t>(), capacity_, feature_size_, width_));
  size_ = static_cast<std::uint64_t>(shape[3].item<std::int64_t>());
  next_ = static_cast<std::uint64_t>(shape[4].item<std::int64_t>());
  restore(features_, read("features"));
  restore(next_features_, read("next_features"));
  restore(actions_, read("actions"));
  restore(rewards_, read("rewards"));
  restore(not_terminal_, read("not_terminal"));
}

EvaluationRecord evaluate(Agent& agent, PersistentEnv& env, std::uint32_t episodes, double gamma,
                          const StepObserver& observer) {
  const auto& space = env.action_space();
  FeatureBuilder fb(agent.layout(), space, env.observation_size());
  std::vector<float> obs(env.observation_size()), feat(fb.size()), action(space.width());
  EvaluationRecord e;
  double sum = 0.0, sum_sq = 0.0, disc_sum = 0.0;
  // Switches per factor, counted from the second step (the first replaces the random abar_0).
  std::vector<double> switches(space.discrete() ? space.num_factors() : 0, 0.0);
  std::vector<float> before(space.width()), seen;
  double transitions = 0.0;
  for (std::uint32_t ep = 0; ep < episodes; ++ep) {
    env.reset(obs);
    fb.reset(env.applied_action());
    double ret = 0.0, disc = 0.0, g = 1.0;
    std::uint32_t t = 0;
    for (; t < env.max_episode_steps(); ++t) {
      fb.build(obs, env.phase(), feat);
      agent.act(feat, env.applied_action(), env.phase(), true, action);
      std::copy(env.applied_action().begin(), env.applied_action().end(), before.begin());
      if (observer) seen.assign(obs.begin(), obs.end());
      const auto r = env.step(action, obs);
      if (observer) observer(ep, t, seen, env.applied_action(), r.reward, r.terminal);
      fb.push(env.applied_action());
      if (t > 0 && !switches.empty()) {
        transitions += 1.0;
        for (std::uint32_t k = 0; k < space.num_factors(); ++k)
          if (!std::equal(before.begin() + space.offset(k),
                          before.begin() + space.offset(k) + space.slice_width(k),
                          env.applied_action().begin() + space.offset(k)))
            switches[k] += 1.0;
      }
      ret += r.reward;
      disc += g * r.reward;
      g *= gamma;
      if (r.terminal) {
        ++t;
        break;
      }
    }
    e.episode_returns.push_back(ret);
    e.episode_discounted.push_back(disc);
    e.episode_steps.push_back(t);
    sum += ret;
    sum_sq += ret * ret;
    disc_sum += disc;
  }
  const double n = episodes;
  e.return_mean = sum / n;
  e.return_std = n > 1 ? std::sqrt(std::max(0.0, (sum_sq - sum * sum / n) / (n - 1))) : 0.0;
  e.discounted_mean = disc_sum / n;
  for (auto& s : switches) s = transitions > 0.0 ? s / transitions : 0.0;
  e.switch_rates = std::move(switches);
  return e;
}

TrainResult train(const EnvFactory& make_env, const TrainOptions& o, const TrainCallbacks& cb) {
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  detail::LoopState st;
  double earlier_seconds = 0.0;  // of the run this one resumes
  auto seconds = [&] {
    return earlier_seconds + std::chrono::duration<double>(clock::now() - start).count();
  };
  torch::manual_seed(o.seed);
  std::mt19937_64 rng(o.seed);

  std::unique_ptr<Env> raw = make_env();
  const ActionSpace space = raw->action_space();
  const auto layout = layout_for(o.algorithm, space, raw->observation_size());
  PersistentEnv* persistent = nullptr;
  std::unique_ptr<Env> env;
  if (layout.persistent_training) {
    auto p = std::make_unique<PersistentEnv>(std::move(raw), o.seed);
    persistent = p.get();
    env = std::move(p);
  } else {
    env = std::move(raw);
  }
  PersistentEnv eval_env(make_env(), o.seed + 7919);

  AgentOptions agent_options = o.agent;
  agent_options.gamma = o.gamma.value_or(env->discount());
  TrainResult result;
  result.agent = std::make_shared<Agent>(space, layout, agent_options);
  Agent& agent = *result.agent;
  FeatureBuilder fb(layout, space, env->observation_size());
  ReplayBuffer buffer(std::min<std::uint64_t>(o.buffer_size, std::max<std::uint64_t>(o.steps, 1)),
                      fb.size(), space.width());
  const std::string key = fmt::format(
      "{} seed {} discrete {} entropy {} buffer {}x{}", to_string(o.algorithm), o.seed,
      to_string(o.agent.discrete_policy), to_string(o.agent.entropy_scope), buffer.capacity(),
      fb.size()) +
      // Only where they differ from the defaults, so that earlier checkpoints still resume.
      (o.agent.std != StdParameterisation::exp_clamp ? " std " + to_string(o.agent.std) : "") +
      (o.agent.critic != CriticKind::twin_q ? " critic " + to_string(o.agent.critic) : "") +
      (o.time_limit_terminal ? " time-limit terminal" : "");
  if (!o.checkpoint.empty() && std::filesystem::exists(o.checkpoint)) {
    detail::load_checkpoint(o.checkpoint, key, agent, buffer, st, rng);
    earlier_seconds = st.seconds;
    for (const auto& e : st.evaluations) {
      result.evaluations.push_back(e);
      if (cb.on_evaluation) cb.on_evaluation(e);
    }
  }
  const std::uint64_t first_step = st.step;

  const std::uint32_t W = space.width(), L = space.period();
  std::vector<float> obs(env->observation_size()), next_obs(obs.size()), feat(fb.size()),
      next_feat(fb.size()), action(W), prev(W);
  std::uint64_t t = 0;
  double ep_return = 0.0;
  // Each episode reseeds the task, so that a resumed run continues exactly.
  auto start_episode = [&] {
    env->seed(derived_seed(o.seed, st.episodes));
    env->reset(obs);
    t = 0;
    ep_return = 0.0;
    if (persistent) std::copy(persistent->applied_action().begin(), persistent->applied_action().end(), prev.begin());
    else random_action(space, rng, prev);
    fb.reset(prev);
    fb.build(obs, 0, feat);
  };
  bool need_reset = true, checkpoint_due = false;
  double last_report = 0.0;
  std::uint64_t step = first_step;
  for (; step < o.steps; ++step) {
    st.step = step;
    if (need_reset && checkpoint_due) {
      st.seconds = seconds();
      detail::save_checkpoint(o.checkpoint, key, agent, o.checkpoint_buffer ? &buffer : nullptr, st, rng);
      checkpoint_due = false;
      if (cb.on_checkpoint) cb.on_checkpoint(step);
    }
    if (cb.stop && cb.stop->load()) {
      result.interrupted = true;
      break;
    }
    if (need_reset) {
      start_episode();
      need_reset = false;
    }
    const auto phase = static_cast<std::uint32_t>(t % L);
    if (step < o.start_steps) random_action(space, rng, action);
    else agent.act(feat, prev, phase, false, action);
    const auto r = env->step(action, next_obs);
    ++t;
    std::span<const float> applied = persistent ? persistent->applied_action() : std::span<const float>(action);
    fb.push(applied);
    fb.build(next_obs, static_cast<std::uint32_t>(t % L), next_feat);
    const bool time_limit = t >= env->max_episode_steps();
    const bool stored_terminal = r.terminal || (o.time_limit_terminal && time_limit);
    buffer.add(feat, layout.stores_applied_action ? applied : std::span<const float>(action),
               r.reward, next_feat, stored_terminal);
    if (cb.on_store) cb.on_store(stored_terminal, time_limit);
    ep_return += r.reward;
    std::copy(applied.begin(), applied.end(), prev.begin());
    std::swap(obs, next_obs);
    std::swap(feat, next_feat);
    if (r.terminal || time_limit) {
      st.last_return = ep_return;
      ++st.episodes;
      need_reset = true;
    }
    if (step + 1 >= o.update_after && buffer.size() >= static_cast<std::uint64_t>(o.batch_size))
      for (std::uint32_t g = 0; g < o.gradient_steps; ++g) {
        const auto stats = agent.update(buffer.sample(o.batch_size, rng));
        st.interval.add(stats);
        if (cb.on_update) cb.on_update(stats);
      }
    if ((step + 1) % o.eval_every == 0 || step + 1 == o.steps) {
      const std::uint64_t index = st.evaluations.size();
      eval_env.seed(evaluation_seed(o.seed, index));
      auto e = evaluate(agent, eval_env, o.eval_episodes, agent_options.gamma);
      e.step = step + 1;
      e.episodes = st.episodes;
      e.train_return = st.last_return;
      st.interval.fill(e);
      if (st.interval.updates == 0) e.alpha = agent.alpha();
      st.interval = {};
      if (cb.exact_objective) e.exact_objective = cb.exact_objective(agent);
      e.seconds = seconds();
      st.evaluations.push_back(e);
      result.evaluations.push_back(e);
      if (cb.on_evaluation) cb.on_evaluation(e);
      const PolicyInfo info{eval_env.name(), o.seed, index, step + 1};
      if (!o.policy.empty() && o.policy_each_evaluation)
        save_policy(step_policy_path(o.policy, step + 1), agent, env->observation_size(), info);
      if (!o.policy.empty() && step + 1 == o.steps)
        save_policy(o.policy, agent, env->observation_size(), info);
      if (o.checkpoint_every == 0) checkpoint_due = !o.checkpoint.empty();
    }
    if (o.checkpoint_every > 0 && (step + 1) % o.checkpoint_every == 0 && step + 1 < o.steps)
      checkpoint_due = !o.checkpoint.empty();
    if (cb.on_progress && seconds() - last_report >= 1.0) {
      last_report = seconds();
      const double rate = static_cast<double>(step + 1 - first_step) / std::max(last_report - earlier_seconds, 1e-9);
      cb.on_progress({step + 1, o.steps, rate, st.last_return,
                      static_cast<double>(o.steps - step - 1) / rate});
    }
  }
  result.steps = step;
  result.seconds = seconds();
  return result;
}

}  // namespace apsolve::apac
