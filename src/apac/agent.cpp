#include "apsolve/apac/agent.hpp"

#include <stdexcept>

#include <fmt/format.h>

#include "apsolve/apac/persistence.hpp"

namespace apsolve::apac {

std::string to_string(Algorithm algorithm) {
  switch (algorithm) {
    case Algorithm::ap_ac: return "ap-ac";
    case Algorithm::sac: return "sac";
    case Algorithm::sac_ap_env: return "sac-ap-env";
    case Algorithm::sac_l: return "sac-l";
    case Algorithm::sac_l_compact: return "sac-l-compact";
  }
  return "?";
}

std::vector<Algorithm> all_algorithms() {
  return {Algorithm::ap_ac, Algorithm::sac, Algorithm::sac_ap_env, Algorithm::sac_l,
          Algorithm::sac_l_compact};
}

Algorithm parse_algorithm(const std::string& name) {
  for (auto a : all_algorithms())
    if (to_string(a) == name) return a;
  throw std::invalid_argument(fmt::format(
      "unknown algorithm '{}' (ap-ac, sac, sac-ap-env, sac-l, sac-l-compact)", name));
}

std::string to_string(DiscretePolicy policy) {
  switch (policy) {
    case DiscretePolicy::straight_through: return "straight-through";
    case DiscretePolicy::one_hot: return "one-hot";
    case DiscretePolicy::relaxed: return "relaxed";
  }
  return "?";
}
std::string to_string(EntropyScope scope) { return scope == EntropyScope::free ? "free" : "all"; }
std::string to_string(StdParameterisation std) {
  return std == StdParameterisation::softplus ? "softplus" : "exp-clamp";
}
std::string to_string(CriticKind critic) { return critic == CriticKind::sac_v1 ? "sac-v1" : "twin-q"; }

DiscretePolicy parse_discrete_policy(const std::string& name) {
  for (auto p : {DiscretePolicy::straight_through, DiscretePolicy::one_hot, DiscretePolicy::relaxed})
    if (to_string(p) == name) return p;
  throw std::invalid_argument(
      fmt::format("unknown discrete policy '{}' (straight-through, one-hot, relaxed)", name));
}

EntropyScope parse_entropy_scope(const std::string& name) {
  for (auto e : {EntropyScope::all, EntropyScope::free})
    if (to_string(e) == name) return e;
  throw std::invalid_argument(fmt::format("unknown entropy scope '{}' (all, free)", name));
}

StdParameterisation parse_std(const std::string& name) {
  for (auto p : {StdParameterisation::exp_clamp, StdParameterisation::softplus})
    if (to_string(p) == name) return p;
  throw std::invalid_argument(fmt::format("unknown standard deviation '{}' (exp-clamp, softplus)", name));
}

CriticKind parse_critic(const std::string& name) {
  for (auto c : {CriticKind::twin_q, CriticKind::sac_v1})
    if (to_string(c) == name) return c;
  throw std::invalid_argument(fmt::format("unknown critic '{}' (twin-q, sac-v1)", name));
}

AgentLayout layout_for(Algorithm algorithm, const ActionSpace& space,
                       std::int64_t observation_size) {
  const std::int64_t L = space.period(), W = space.width();
  AgentLayout l;
  l.algorithm = algorithm;
  l.feature_size = observation_size;
  switch (algorithm) {
    case Algorithm::ap_ac:
      l.heads = L;
      l.previous_action_input = true;
      l.stores_applied_action = true;
      break;
    case Algorithm::sac: l.persistent_training = false; break;
    case Algorithm::sac_ap_env: break;
    case Algorithm::sac_l: l.feature_size += L * W + L; break;          // last L actions, t mod L
    case Algorithm::sac_l_compact: l.feature_size += W + L; break;      // last action, t mod L
  }
  return l;
}

MultiHeadMLPImpl::MultiHeadMLPImpl(std::int64_t in, const std::vector<std::int64_t>& hidden,
                                   std::int64_t out_per_head, std::int64_t num_heads)
    : heads(num_heads), out(out_per_head) {
  trunk = register_module("trunk", torch::nn::Sequential());
  std::int64_t width = in;
  for (auto h : hidden) {
    trunk->push_back(torch::nn::Linear(width, h));
    trunk->push_back(torch::nn::ReLU());
    width = h;
  }
  head = register_module("head", torch::nn::Linear(width, heads * out));
}

torch::Tensor MultiHeadMLPImpl::forward(torch::Tensor x) {
  return head->forward(trunk->forward(x)).view({x.size(0), heads, out});
}

torch::Tensor tiled_critic_input(const torch::Tensor& features, const torch::Tensor& previous,
                                 const torch::Tensor& proposals, const torch::Tensor& masks) {
  const auto B = features.size(0), H = proposals.size(1);
  auto projected = masks.unsqueeze(0) * proposals + (1.0 - masks).unsqueeze(0) * previous.unsqueeze(1);
  auto tiled = torch::cat({features.unsqueeze(1).expand({B, H, features.size(1)}), projected}, -1);
  return tiled.reshape({B * H, tiled.size(2)});
}

Agent::Agent(const ActionSpace& space, AgentLayout layout, AgentOptions options)
    : space_(space), layout_(layout), options_(std::move(options)), width_(space.width()) {
  for (std::uint32_t k = 0; k < space.num_factors(); ++k) slices_.push_back(space.slice_width(k));
  const auto H = layout_.heads;
  const auto actor_in = layout_.feature_size + (layout_.previous_action_input ? width_ : 0);
  const auto actor_out = space.discrete() ? width_ : 2 * width_;
  actor_ = MultiHeadMLP(actor_in, options_.hidden, actor_out, H);
  for (int i = 0; i < 2; ++i) {
    critic_[i] = MultiHeadMLP(layout_.feature_size + width_, options_.hidden, 1, H);
    target_[i] = MultiHeadMLP(layout_.feature_size + width_, options_.hidden, 1, H);
    torch::NoGradGuard guard;
    auto src = critic_[i]->parameters();
    auto dst = target_[i]->parameters();
    for (std::size_t j = 0; j < src.size(); ++j) dst[j].copy_(src[j]);
  }
  actor_opt_ = std::make_unique<torch::optim::Adam>(
      actor_->parameters(), torch::optim::AdamOptions(options_.learning_rate));
  critic_params_ = critic_[0]->parameters();
  target_params_ = target_[0]->parameters();
  for (auto& p : critic_[1]->parameters()) critic_params_.push_back(p);
  for (auto& p : target_[1]->parameters()) target_params_.push_back(p);
  critic_opt_ = std::make_unique<torch::optim::Adam>(
      critic_params_, torch::optim::AdamOptions(options_.learning_rate));
  source_params_ = critic_params_;
  if (options_.critic == CriticKind::sac_v1) {
    if (layout_.algorithm == Algorithm::ap_ac)
      throw std::invalid_argument("the sac-v1 critic is for the single-head baselines, not ap-ac");
    value_ = MultiHeadMLP(layout_.feature_size, options_.hidden, 1, 1);
    value_target_ = MultiHeadMLP(layout_.feature_size, options_.hidden, 1, 1);
    source_params_ = value_->parameters();
    target_params_ = value_target_->parameters();
    torch::NoGradGuard guard;
    for (std::size_t j = 0; j < source_params_.size(); ++j) target_params_[j].copy_(source_params_[j]);
    value_opt_ = std::make_unique<torch::optim::Adam>(
        value_->parameters(), torch::optim::AdamOptions(options_.learning_rate));
  }

  tune_alpha_ = !options_.alpha && !space.discrete();
  const double log_alpha0 = options_.alpha ? std::log(*options_.alpha)
                                           : (space.discrete() ? std::log(0.01) : options_.initial_log_alpha);
  log_alpha_ = torch::full({1}, log_alpha0, torch::requires_grad(tune_alpha_));
  if (tune_alpha_)
    alpha_opt_ = std::make_unique<torch::optim::Adam>(
        std::vector<torch::Tensor>{log_alpha_}, torch::optim::AdamOptions(options_.learning_rate));

  // Phase tables: AP-AC's mask_t and heads t, t+1 mod L; the baselines' single free phase.
  std::vector<float> m, mn;
  std::vector<std::int64_t> h, hn;
  for (std::int64_t t = 0; t < H; ++t) {
    const bool ap = layout_.algorithm == Algorithm::ap_ac;
    auto mt = ap ? free_entries_mask(space, static_cast<std::uint32_t>(t))
                 : std::vector<float>(width_, 1.0f);
    auto mt1 = ap ? free_entries_mask(space, static_cast<std::uint32_t>((t + 1) % H))
                  : std::vector<float>(width_, 1.0f);
    m.insert(m.end(), mt.begin(), mt.end());
    mn.insert(mn.end(), mt1.begin(), mt1.end());
    h.push_back(t);
    hn.push_back((t + 1) % H);
  }
  masks_ = torch::tensor(m).view({H, width_});
  next_masks_ = torch::tensor(mn).view({H, width_});
  heads_ = torch::tensor(h);
  next_heads_ = torch::tensor(hn);

  // Factor masks of the entropy term: all ones unless AP-AC counts only the free factors.
  const std::int64_t K = space.num_factors();
  const bool scoped = layout_.algorithm == Algorithm::ap_ac &&
                      options_.entropy_scope == EntropyScope::free;
  factor_masks_ = torch::ones({H, K});
  next_factor_masks_ = torch::ones({H, K});
  target_entropy_ = torch::full({H}, -static_cast<double>(width_), torch::kFloat);  // App. G
  if (scoped)
    for (std::int64_t t = 0; t < H; ++t) {
      double free_width = 0.0;
      for (std::int64_t k = 0; k < K; ++k) {
        const auto kk = static_cast<std::uint32_t>(k);
        const bool now = space.schedule().is_free(kk, static_cast<std::uint32_t>(t));
        const bool next = space.schedule().is_free(kk, static_cast<std::uint32_t>((t + 1) % H));
        factor_masks_[t][k] = now ? 1.0f : 0.0f;
        next_factor_masks_[t][k] = next ? 1.0f : 0.0f;
        if (now) free_width += space.slice_width(kk);
      }
      target_entropy_[t] = -free_width;
    }
}

torch::Tensor Agent::entropy_log_prob(const Sample& sample, const torch::Tensor& factor_masks) const {
  if (options_.entropy_scope == EntropyScope::all || layout_.algorithm != Algorithm::ap_ac)
    return sample.log_prob;
  return (sample.factor_log_prob * factor_masks.unsqueeze(0)).sum(-1);
}

void Agent::save(torch_archive::OutputArchive& archive) const {
  const auto put = [&](const char* key, const auto& object) {
    torch_archive::OutputArchive sub;
    object.save(sub);
    archive.write(key, sub);
  };
  put("actor", *actor_);
  put("critic0", *critic_[0]);
  put("critic1", *critic_[1]);
  put("target0", *target_[0]);
  put("target1", *target_[1]);
  put("actor_opt", *actor_opt_);
  put("critic_opt", *critic_opt_);
  if (alpha_opt_) put("alpha_opt", *alpha_opt_);
  if (value_) {
    put("value", *value_);
    put("value_target", *value_target_);
    put("value_opt", *value_opt_);
  }
  archive.write("log_alpha", log_alpha_);
}

void Agent::load(torch_archive::InputArchive& archive) {
  const auto get = [&](const char* key, auto& object) {
    torch_archive::InputArchive sub;
    archive.read(key, sub);
    object.load(sub);
  };
  get("actor", *actor_);
  get("critic0", *critic_[0]);
  get("critic1", *critic_[1]);
  get("target0", *target_[0]);
  get("target1", *target_[1]);
  get("actor_opt", *actor_opt_);
  get("critic_opt", *critic_opt_);
  if (alpha_opt_) get("alpha_opt", *alpha_opt_);
  if (value_) {
    get("value", *value_);
    get("value_target", *value_target_);
    get("value_opt", *value_opt_);
  }
  torch::Tensor log_alpha;
  archive.read("log_alpha", log_alpha);
  torch::NoGradGuard guard;
  log_alpha_.copy_(log_alpha);
}

double Agent::alpha() const { return std::exp(log_alpha_.item<double>()); }

torch::Tensor Agent::actor_input(const torch::Tensor& features,
                                 const torch::Tensor& previous) const {
  return layout_.previous_action_input ? torch::cat({features, previous}, -1) : features;
}

Sample Agent::sample_from(const torch::Tensor& out) {
  if (space_.discrete()) {
    const auto g = gumbel_noise(out.sizes());
    switch (options_.discrete_policy) {
      case DiscretePolicy::relaxed: return relaxed_categorical(out, g, slices_, options_.temperature);
      case DiscretePolicy::one_hot: return one_hot_categorical(out, g, slices_, options_.temperature);
      case DiscretePolicy::straight_through: break;
    }
    return straight_through_categorical(out, g, slices_, options_.temperature);
  }
  auto mean = out.narrow(-1, 0, width_);
  auto raw = out.narrow(-1, width_, width_);
  // log softplus(x) is x to within exp(x)/2 below -20, where softplus would underflow.
  auto log_std = options_.std == StdParameterisation::softplus
                     ? torch::where(raw < -20.0, raw, torch::log(torch::softplus(raw)))
                     : raw.clamp(-20.0, 2.0);
  return squashed_gaussian(mean, log_std, torch::randn_like(mean));
}

Sample Agent::sample_policy(const torch::Tensor& features, const torch::Tensor& previous) {
  return sample_from(actor_->forward(actor_input(features, previous)));
}

torch::Tensor Agent::min_tiled_q(MultiHeadMLP (&nets)[2], const torch::Tensor& features,
                                 const torch::Tensor& previous, const torch::Tensor& proposals,
                                 const torch::Tensor& masks, const torch::Tensor& head_of_row) {
  const auto B = features.size(0), H = proposals.size(1);
  // One tiled input for both critics: building it is a third of the forward cost at L = 6.
  const auto x = tiled_critic_input(features, previous, proposals, masks);
  const auto index = head_of_row.view({1, H, 1}).expand({B, H, 1});
  auto q0 = nets[0]->forward(x).view({B, H, -1}).gather(2, index).squeeze(2);
  auto q1 = nets[1]->forward(x).view({B, H, -1}).gather(2, index).squeeze(2);
  return torch::min(q0, q1);
}

torch::Tensor Agent::critic_targets(const Batch& b, const Sample& next) {
  torch::NoGradGuard guard;
  if (value_)  // SAC v1: through the target value network, no next action
    return b.reward + options_.gamma * b.not_terminal * value_target_->forward(b.next_features).squeeze(2);
  // Row t bootstraps through head t+1: its sample, its mask (Gamma_{t+1,a}), its Q head.
  const Sample row_next{next.action.index_select(1, next_heads_),
                        next.log_prob.index_select(1, next_heads_),
                        next.factor_log_prob.index_select(1, next_heads_), {}};
  const auto& a_next = row_next.action;
  auto logp_next = entropy_log_prob(row_next, next_factor_masks_);
  auto q = min_tiled_q(target_, b.next_features, b.action, a_next, next_masks_, next_heads_);
  return b.reward + options_.gamma * b.not_terminal * (q - alpha() * logp_next);
}

UpdateStats Agent::update(const Batch& b) {
  UpdateStats stats;
  const double alpha_now = alpha();
  // Critics, Eq. 9: every sample trains every head.
  torch::Tensor y;
  {
    torch::NoGradGuard guard;
    y = critic_targets(b, value_ ? Sample{} : sample_policy(b.next_features, b.action));
  }
  auto sa = torch::cat({b.features, b.action}, -1);
  auto q1 = critic_[0]->forward(sa).squeeze(2), q2 = critic_[1]->forward(sa).squeeze(2);
  auto critic_loss = 0.5 * ((q1 - y).pow(2).mean() + (q2 - y).pow(2).mean());
  critic_opt_->zero_grad();
  critic_loss.backward();
  critic_opt_->step();

  // Actor, Eq. 10: AP-AC reads (a, s') from each sample as (abar, s); the baselines read s.
  const bool ap = layout_.algorithm == Algorithm::ap_ac;
  const auto& states = ap ? b.next_features : b.features;
  // The critics are constants here: skipping their weight gradients saves a third of the
  // tiled backward pass.
  for (auto& p : critic_params_) p.requires_grad_(false);
  auto cur = sample_policy(states, b.action);
  const auto& differentiable = cur.relaxed.defined() ? cur.relaxed : cur.action;
  auto q = min_tiled_q(critic_, states, b.action, differentiable, masks_, heads_);
  auto log_prob = entropy_log_prob(cur, factor_masks_);
  auto actor_loss = (alpha_now * log_prob - q).mean();
  actor_opt_->zero_grad();
  actor_loss.backward();
  actor_opt_->step();
  for (auto& p : critic_params_) p.requires_grad_(true);

  if (value_) {
    // SAC v1's V(s) against min_i Q_i(s, a~) - alpha log pi(a~|s) at the actor step's sample.
    auto v = value_->forward(states).squeeze(2);
    auto value_loss = (v - (q - alpha_now * log_prob).detach()).pow(2).mean();
    value_opt_->zero_grad();
    value_loss.backward();
    value_opt_->step();
  }

  if (tune_alpha_) {
    auto alpha_loss = -(log_alpha_ * (log_prob.detach() + target_entropy_)).mean();
    alpha_opt_->zero_grad();
    alpha_loss.backward();
    alpha_opt_->step();
  }
  {
    // Soft target update of all parameters in two fused calls.
    torch::NoGradGuard guard;
    at::_foreach_mul_(target_params_, 1.0 - options_.tau);
    at::_foreach_add_(target_params_, source_params_, options_.tau);
  }
  stats.critic_loss = critic_loss.item<double>();
  stats.actor_loss = actor_loss.item<double>();
  stats.alpha = alpha_now;
  stats.log_prob = log_prob.mean().item<double>();
  return stats;
}

void Agent::act(std::span<const float> features, std::span<const float> previous,
                std::uint32_t phase, bool deterministic, std::span<float> out) {
  torch::NoGradGuard guard;
  auto f = torch::from_blob(const_cast<float*>(features.data()),
                            {1, static_cast<std::int64_t>(features.size())});
  auto p = torch::from_blob(const_cast<float*>(previous.data()), {1, width_});
  auto head = actor_->forward(actor_input(f, p)).select(1, phase % layout_.heads);  // [1, D]
  torch::Tensor a;
  if (space_.discrete())
    a = deterministic ? categorical_mode(head, slices_) : sample_from(head.unsqueeze(1)).action.squeeze(1);
  else
    a = deterministic ? squashed_gaussian_mode(head.narrow(-1, 0, width_))
                      : sample_from(head.unsqueeze(1)).action.squeeze(1);
  a = a.contiguous();
  std::copy_n(a.data_ptr<float>(), width_, out.data());
}

}  // namespace apsolve::apac
