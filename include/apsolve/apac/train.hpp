// Algorithm 2's loop for every algorithm of Section 6: act, project (for the persistent ones),
// store, one gradient step per environment step, and deterministic evaluation every N steps on
// the c-persistent environment (the mean action for continuous factors, the greedy one for
// discrete ones), as in Section 6.2.
#pragma once
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <random>

#include "apsolve/apac/agent.hpp"
#include "apsolve/apac/persistence.hpp"

namespace apsolve::apac {

// Inputs of the baselines (Section 6): the observation, then for SAC-L the last L applied
// actions (most recent first), for SAC-L-compact the last applied action, and for both the
// one-hot t mod L. AP-AC and the other two see the observation only.
class FeatureBuilder {
public:
  FeatureBuilder(const AgentLayout& layout, const ActionSpace& space, std::uint32_t obs_size);
  std::uint32_t size() const { return size_; }
  void reset(std::span<const float> applied);  // the history starts as L copies of abar_0
  void push(std::span<const float> applied);   // after each step
  void build(std::span<const float> observation, std::uint32_t phase, std::span<float> out) const;

private:
  Algorithm algorithm_;
  std::uint32_t obs_size_, width_, period_, size_;
  std::vector<float> history_;  // L actions, ring
  std::uint32_t newest_ = 0;
};

class ReplayBuffer {
public:
  ReplayBuffer(std::uint64_t capacity, std::uint32_t feature_size, std::uint32_t width);
  void add(std::span<const float> features, std::span<const float> action, double reward,
           std::span<const float> next_features, bool terminal);
  std::uint64_t size() const { return size_; }
  std::uint64_t capacity() const { return capacity_; }
  Batch sample(std::int64_t batch_size, std::mt19937_64& rng) const;
  // The stored transitions and the write position, for checkpoints; load refuses a buffer of
  // another shape (std::invalid_argument).
  void save(torch::serialize::OutputArchive& archive) const;
  void load(torch::serialize::InputArchive& archive);

private:
  std::uint64_t capacity_, size_ = 0, next_ = 0;
  std::uint32_t feature_size_, width_;
  std::vector<float> features_, actions_, rewards_, next_features_, not_terminal_;
};

using EnvFactory = std::function<std::unique_ptr<Env>()>;

// Defaults are the paper's Table 1 and, where it is silent, the authors' code (docs/apac.md,
// "Settings": each with its file and line there).
struct TrainOptions {
  Algorithm algorithm = Algorithm::ap_ac;
  AgentOptions agent;               // agent.gamma is replaced by `gamma` or the env's discount
  std::optional<double> gamma;      // unset: the environment's discount()
  std::uint64_t steps = 100000;
  std::uint64_t start_steps = 10000;  // uniformly random actions before the policy acts
  std::uint64_t update_after = 1000;  // the first gradient step follows step update_after
  std::uint64_t buffer_size = 1000000;
  std::int64_t batch_size = 100;
  std::uint32_t gradient_steps = 1;
  std::uint64_t eval_every = 10000;
  std::uint32_t eval_episodes = 30;
  std::uint64_t seed = 1;
  // A time-limit end stored as terminal (no bootstrap past it), as the authors' code does;
  // false: only absorbing ends (falls) are terminal.
  bool time_limit_terminal = false;
  // A checkpoint file (empty: none). Written atomically at the first episode boundary after
  // every `checkpoint_every` steps (0: after each evaluation): agent, optimisers, replay buffer
  // (unless checkpoint_buffer is false), random generators, the evaluations so far. When the
  // file exists, train() resumes from it; with the buffer it reproduces the uninterrupted run
  // (each training episode reseeds the task from (seed, episode), each evaluation from
  // (seed, evaluation)); without it the resumed run refills an empty buffer.
  std::string checkpoint;
  std::uint64_t checkpoint_every = 0;
  bool checkpoint_buffer = true;
  // The final actor (policy.hpp), written after the last evaluation (empty: none); with
  // policy_each_evaluation also each evaluation's, as STEM-stepN.policy beside it.
  std::string policy;
  bool policy_each_evaluation = false;
};

struct EvaluationRecord {
  std::uint64_t step = 0, episodes = 0;  // environment steps and training episodes so far
  double return_mean = 0.0, return_std = 0.0;  // undiscounted, over the evaluation episodes
  double discounted_mean = 0.0;                // sum gamma^t r_t, the tabular objective
  double train_return = 0.0;                   // last finished training episode
  // Means over the gradient steps since the previous evaluation; log_prob is the entropy
  // term's (for the straight-through categorical: -H(pi), summed over the counted factors).
  double alpha = 0.0, critic_loss = 0.0, actor_loss = 0.0, log_prob = 0.0;
  std::uint64_t updates = 0;                   // gradient steps in that mean
  // Discrete tasks: per factor, the fraction of evaluation steps whose applied value differs
  // from the step before's (SUMO: how often each junction switches).
  std::vector<double> switch_rates;
  double seconds = 0.0;
  std::optional<double> exact_objective;       // TrainCallbacks::exact_objective, when given
  // Per evaluation episode (not kept in checkpoints): return, discounted return, steps.
  std::vector<double> episode_returns, episode_discounted;
  std::vector<std::uint32_t> episode_steps;
};

struct TrainProgress {
  std::uint64_t step = 0, total = 0;
  double steps_per_second = 0.0, last_return = 0.0, eta_seconds = 0.0;
};

struct TrainResult {
  std::vector<EvaluationRecord> evaluations;
  std::shared_ptr<Agent> agent;
  std::uint64_t steps = 0;
  double seconds = 0.0;
  bool interrupted = false;
};

struct TrainCallbacks {
  std::function<void(const EvaluationRecord&)> on_evaluation;
  std::function<void(const TrainProgress&)> on_progress;  // about once a second
  const std::atomic<bool>* stop = nullptr;            // checked every step
  // The exact objective of the greedy policy at each evaluation (tabular tasks:
  // exact_greedy_objective).
  std::function<double(Agent&)> exact_objective;
  std::function<void(const UpdateStats&)> on_update;  // after each gradient step
  // After each checkpoint is written; `step` is the next step the run will take.
  std::function<void(std::uint64_t step)> on_checkpoint;
  // After each transition is stored: whether it was stored as terminal, and whether it ended
  // its episode by the time limit.
  std::function<void(bool stored_terminal, bool time_limit)> on_store;
};

// On resume, on_evaluation is first called for each evaluation the checkpoint holds.
TrainResult train(const EnvFactory& make_env, const TrainOptions& options,
                  const TrainCallbacks& callbacks = {});

// Called at each step of an evaluation: the observation the action was chosen from, the
// applied action, the reward, whether the step was terminal.
using StepObserver = std::function<void(std::uint32_t episode, std::uint32_t t,
                                        std::span<const float> observation,
                                        std::span<const float> applied, double reward, bool terminal)>;

// Deterministic returns of `agent` on a c-persistent copy of the task: mean, std, discounted
// mean and each episode's numbers over `episodes` episodes.
EvaluationRecord evaluate(Agent& agent, PersistentEnv& env, std::uint32_t episodes, double gamma,
                          const StepObserver& observer = {});
// The task's seed for evaluation `index` of the run with seed `run_seed`.
std::uint64_t evaluation_seed(std::uint64_t run_seed, std::uint64_t index);

}  // namespace apsolve::apac
