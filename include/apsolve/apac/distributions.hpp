// The two reparameterised policy distributions of Section 4: the tanh-squashed diagonal
// Gaussian for continuous factors (SAC, Haarnoja et al. 2018, App. C) and the relaxed one-hot
// categorical (Concrete / Gumbel-softmax; Maddison et al. 2017, Jang et al. 2017) for discrete
// ones, one independent distribution per factor slice. Noise is passed in, so that tests can
// recompute a sample by hand.
#pragma once
#include <cstdint>
#include <vector>

#include <torch/torch.h>

namespace apsolve::apac {

struct Sample {
  torch::Tensor action;           // [..., W]
  torch::Tensor log_prob;         // [...]: the entropy term's log-probability, summed over factors
  torch::Tensor factor_log_prob;  // [..., K]: the same per factor (K = W for continuous factors)
  // one_hot_categorical only: the relaxed sample behind the one-hot `action`, which the
  // actor's objective differentiates through; undefined otherwise.
  torch::Tensor relaxed;
};

// a = tanh(u), u = mean + exp(log_std) * eps. The density of a on (-1,1)^W is
//   sum_i log N(u_i; mean_i, std_i) - log(1 - tanh(u_i)^2),
// the Jacobian term computed as 2 (log 2 - u - softplus(-2u)) to stay finite for large |u|.
Sample squashed_gaussian(const torch::Tensor& mean, const torch::Tensor& log_std,
                         const torch::Tensor& eps);
torch::Tensor squashed_gaussian_log_prob(const torch::Tensor& mean, const torch::Tensor& log_std,
                                         const torch::Tensor& u);

// Per factor slice of `sizes` (summing to W): x = log_softmax((logits + g) / temperature),
// action = exp(x) on the simplex; g is standard Gumbel noise. log_prob is the Concrete density
//   log (n-1)! + (n-1) log T + sum_i (l_i - (T+1) x_i) - n logsumexp_i (l_i - T x_i)
// evaluated on the log-space sample x, so it stays finite when some y_i underflow.
Sample relaxed_categorical(const torch::Tensor& logits, const torch::Tensor& gumbel,
                           const std::vector<std::int64_t>& sizes, double temperature);
torch::Tensor relaxed_categorical_log_prob(const torch::Tensor& logits, const torch::Tensor& log_y,
                                           const std::vector<std::int64_t>& sizes,
                                           double temperature);

// The straight-through categorical: the executed action is the exact one-hot
// argmax_i (l_i + g_i) per slice (a Gumbel-max sample of the categorical softmax(l)), its
// gradient that of the relaxed sample at `temperature` (Jang et al. 2017, Sec. 2.2). The
// entropy term is the exact categorical one: log_prob = sum_i p_i log p_i = -H(softmax(l)) per
// factor, the expectation of log pi(a), differentiable in the logits.
Sample straight_through_categorical(const torch::Tensor& logits, const torch::Tensor& gumbel,
                                    const std::vector<std::int64_t>& sizes, double temperature);
// The same one-hot action and entropy term, with the relaxed sample kept beside it (and the
// action carrying no gradient): the actor evaluates Q at the relaxed sample, as the paper's
// reparameterisation does, while the executed and stored actions are exact one-hots.
Sample one_hot_categorical(const torch::Tensor& logits, const torch::Tensor& gumbel,
                           const std::vector<std::int64_t>& sizes, double temperature);
// -H(softmax(l_k)) per slice k: [..., K].
torch::Tensor categorical_neg_entropy(const torch::Tensor& logits,
                                      const std::vector<std::int64_t>& sizes);

// Deterministic evaluation (Section 6.2): tanh(mean), or the one-hot argmax of each slice.
torch::Tensor squashed_gaussian_mode(const torch::Tensor& mean);
torch::Tensor categorical_mode(const torch::Tensor& logits, const std::vector<std::int64_t>& sizes);

// Standard Gumbel noise -log(-log U) of the given shape, from torch's generator.
torch::Tensor gumbel_noise(at::IntArrayRef shape);

}  // namespace apsolve::apac
