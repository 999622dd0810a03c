// AP-AC (Section 4, Eq. 9-10, Algorithm 2) and the four SAC baselines of Section 6, as one
// actor-critic switched by its layout:
//   - AP-AC: an actor with L heads pi_t(a | abar, s) and twin critics with L heads Q_t(s, a);
//     every replay sample trains every head (the batch is tiled by L), targets go through head
//     (t+1) mod L and Gamma_{t+1,a}, the actor's objective through head t and Gamma_{t,a};
//   - SAC, SAC in AP-Env, SAC-L, SAC-L-compact: one head, no projection (the environment is a
//     black box to them), inputs as Section 6 lists them (FeatureBuilder, train.hpp, builds
//     them).
// Everything else is SAC's: clipped double Q, soft target updates, entropy regularisation
// (tuned to -dim(A) for continuous actions, fixed for discrete ones).
#pragma once
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "apsolve/apac/distributions.hpp"
#include "apsolve/apac/env.hpp"

namespace apsolve::apac {

enum class Algorithm { ap_ac, sac, sac_ap_env, sac_l, sac_l_compact };
std::string to_string(Algorithm algorithm);
Algorithm parse_algorithm(const std::string& name);  // throws std::invalid_argument
std::vector<Algorithm> all_algorithms();

// How a discrete policy samples and what its entropy term is (docs/apac.md, "Variants"); the
// default is one_hot:
//   straight_through: executes and stores exact one-hots (Gumbel-max), reparameterised through
//     the relaxed sample, entropy term the exact categorical -H(pi) per factor;
//   relaxed: the earlier variant, executing the relaxed (Concrete) sample and using its
//     log-density at `temperature`, which at 0.1 is ~44 per factor for a uniform policy.
//   one_hot: executes and stores the same one-hots with the same entropy term, but the actor's
//     objective evaluates Q at the relaxed sample (the paper's reparameterised gradient).
enum class DiscretePolicy { straight_through, one_hot, relaxed };
// Which factors the entropy term and the tuned alpha's target count at phase t:
//   all: every factor (the paper's -dim(A));
//   free: only those Gamma lets change at t; the target is -(free dimensions at t), and the
//     discarded ones, which get no Q gradient, do not drive alpha. Baselines: always all.
enum class EntropyScope { all, free };
// The Gaussian's standard deviation from the actor's second output x: exp(clamp(x, -20, 2))
// (SAC's reference code, the default) or softplus(x) (the authors' code, APAC.py:93).
enum class StdParameterisation { exp_clamp, softplus };
// The critics: twin Q with the minimum in the target (SAC v2, the default), or SAC v1 (the
// authors' SAC.py): a state-value network V and its soft-updated target, the Q target
// r + gamma V'(s'), V's target min_i Q_i(s, a~) - alpha log pi(a~|s). Single-head baselines only.
enum class CriticKind { twin_q, sac_v1 };
std::string to_string(DiscretePolicy policy);
std::string to_string(EntropyScope scope);
std::string to_string(StdParameterisation std);
std::string to_string(CriticKind critic);
DiscretePolicy parse_discrete_policy(const std::string& name);  // throws std::invalid_argument
EntropyScope parse_entropy_scope(const std::string& name);      // throws std::invalid_argument
StdParameterisation parse_std(const std::string& name);        // throws std::invalid_argument
CriticKind parse_critic(const std::string& name);              // throws std::invalid_argument

// Table 1's hyperparameters are the defaults.
struct AgentOptions {
  std::vector<std::int64_t> hidden{100, 100};
  double learning_rate = 3e-4;
  double gamma = 0.99;
  double tau = 0.005;
  double temperature = 0.1;     // of the relaxed categorical
  std::optional<double> alpha;  // fixed entropy coefficient; unset: tuned (continuous), 0.01 (discrete)
  double initial_log_alpha = 1.0;  // start of the tuned coefficient's log (the authors': APAC.py:193)
  DiscretePolicy discrete_policy = DiscretePolicy::one_hot;
  EntropyScope entropy_scope = EntropyScope::all;
  StdParameterisation std = StdParameterisation::exp_clamp;
  CriticKind critic = CriticKind::twin_q;
};

// What one algorithm's networks see and how many heads they have.
struct AgentLayout {
  Algorithm algorithm = Algorithm::ap_ac;
  std::int64_t heads = 1;          // L for AP-AC
  std::int64_t feature_size = 0;   // the state part of the actor's and critics' input
  bool previous_action_input = false;  // AP-AC's pi_t(a | abar, s)
  bool persistent_training = true;     // false for SAC, trained without persistence
  bool stores_applied_action = false;  // AP-AC stores abar; the baselines their own proposal
};
AgentLayout layout_for(Algorithm algorithm, const ActionSpace& space,
                       std::int64_t observation_size);

// A multi-head MLP: a shared ReLU trunk, one linear head per phase; output [B, heads, out].
struct MultiHeadMLPImpl : torch::nn::Module {
  MultiHeadMLPImpl(std::int64_t in, const std::vector<std::int64_t>& hidden, std::int64_t out,
                   std::int64_t heads);
  torch::Tensor forward(torch::Tensor x);
  torch::nn::Sequential trunk{nullptr};
  torch::nn::Linear head{nullptr};  // all heads in one layer, reshaped
  std::int64_t heads = 1, out = 1;
};
TORCH_MODULE(MultiHeadMLP);

struct Batch {
  torch::Tensor features, action, reward, next_features, not_terminal;  // [B,O] [B,W] [B,1] ...
};

struct UpdateStats {
  double critic_loss = 0.0, actor_loss = 0.0, alpha = 0.0, log_prob = 0.0;
};

namespace torch_archive = torch::serialize;

// Row b*H + t is (features[b], Gamma(previous[b], proposals[b,t]) under masks[t]), where
// Gamma keeps `previous` where masks[t] is 0: the tiled critic input of Eq. 9-10.
torch::Tensor tiled_critic_input(const torch::Tensor& features, const torch::Tensor& previous,
                                 const torch::Tensor& proposals, const torch::Tensor& masks);

class Agent {
public:
  Agent(const ActionSpace& space, AgentLayout layout, AgentOptions options);

  const AgentLayout& layout() const { return layout_; }
  const AgentOptions& options() const { return options_; }
  const ActionSpace& space() const { return space_; }
  // Samples (or, deterministic, takes the mode of) head `phase mod heads`; `previous` is abar.
  void act(std::span<const float> features, std::span<const float> previous,
           std::uint32_t phase, bool deterministic, std::span<float> out);
  UpdateStats update(const Batch& batch);

  // Policy heads on a batch: samples [B,H,W] with log-densities [B,H].
  Sample sample_policy(const torch::Tensor& features, const torch::Tensor& previous);
  // y_t of Eq. 9 for every head t, [B,H], from given next-action samples of every head.
  torch::Tensor critic_targets(const Batch& batch, const Sample& next);
  double alpha() const;
  // The entropy term's log-probability of each row's sample, [B,H]: summed over every factor,
  // or (EntropyScope::free) over the factors where factor_masks [H,K] is 1 for row t.
  torch::Tensor entropy_log_prob(const Sample& sample, const torch::Tensor& factor_masks) const;
  // The tuned alpha's target per head, [H]: -dim(A), or -(free dimensions at t).
  const torch::Tensor& target_entropy() const { return target_entropy_; }
  const torch::Tensor& factor_masks() const { return factor_masks_; }  // [H, K]: free at t
  const torch::Tensor& next_factor_masks() const { return next_factor_masks_; }  // at t+1

  // Networks, optimiser states and alpha, for checkpoints (train.hpp).
  void save(torch_archive::OutputArchive& archive) const;
  void load(torch_archive::InputArchive& archive);

  MultiHeadMLP& actor() { return actor_; }
  const MultiHeadMLP& actor() const { return actor_; }
  MultiHeadMLP& value() { return value_; }  // SAC v1's V; null for twin Q
  MultiHeadMLP& critic(int i) { return critic_[i]; }
  MultiHeadMLP& target(int i) { return target_[i]; }
  const torch::Tensor& masks() const { return masks_; }  // [H, W]: mask of each phase

private:
  torch::Tensor actor_input(const torch::Tensor& features, const torch::Tensor& previous) const;
  Sample sample_from(const torch::Tensor& out);
  // min_i Q_i(features, Gamma(previous, proposals) under masks), picked at head t for row t:
  // [B,H].
  torch::Tensor min_tiled_q(MultiHeadMLP (&nets)[2], const torch::Tensor& features,
                            const torch::Tensor& previous, const torch::Tensor& proposals,
                            const torch::Tensor& masks, const torch::Tensor& head_of_row);

  ActionSpace space_;
  AgentLayout layout_;
  AgentOptions options_;
  std::vector<std::int64_t> slices_;
  std::int64_t width_ = 0;
  MultiHeadMLP actor_{nullptr};
  MultiHeadMLP critic_[2] = {MultiHeadMLP{nullptr}, MultiHeadMLP{nullptr}};
  MultiHeadMLP target_[2] = {MultiHeadMLP{nullptr}, MultiHeadMLP{nullptr}};
  MultiHeadMLP value_{nullptr}, value_target_{nullptr};  // SAC v1 only
  std::unique_ptr<torch::optim::Adam> actor_opt_, critic_opt_, alpha_opt_, value_opt_;
  std::vector<torch::Tensor> critic_params_;  // both critics', in one order
  // The soft update's source and target: the critics' (twin Q) or V's (SAC v1).
  std::vector<torch::Tensor> source_params_, target_params_;
  torch::Tensor log_alpha_;
  torch::Tensor target_entropy_;  // [H]
  bool tune_alpha_ = false;
  torch::Tensor masks_, next_masks_, heads_, next_heads_;  // per phase t: mask_t, mask_{t+1}, t, t+1
  torch::Tensor factor_masks_, next_factor_masks_;         // [H, K]: factor free at t, t+1
};

}  // namespace apsolve::apac
