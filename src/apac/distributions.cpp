#include "apsolve/apac/distributions.hpp"

#include <cmath>
#include <numbers>

namespace apsolve::apac {
namespace {

torch::Tensor gaussian_log_prob(const torch::Tensor& mean, const torch::Tensor& log_std,
                                const torch::Tensor& u) {
  const double half_log_2pi = 0.5 * std::log(2.0 * std::numbers::pi);
  auto z = (u - mean) * torch::exp(-log_std);
  return -0.5 * z * z - log_std - half_log_2pi;
}

// log(1 - tanh(u)^2), stable for large |u|.
torch::Tensor log_tanh_jacobian(const torch::Tensor& u) {
  return 2.0 * (std::log(2.0) - u - torch::softplus(-2.0 * u));
}

// The Concrete log-density of each slice k: [..., K].
torch::Tensor relaxed_factor_log_prob(const torch::Tensor& logits, const torch::Tensor& log_y,
                                      const std::vector<std::int64_t>& sizes, double temperature) {
  auto l = logits.split_with_sizes(sizes, -1);
  auto x = log_y.split_with_sizes(sizes, -1);
  std::vector<torch::Tensor> parts;
  for (std::size_t k = 0; k < sizes.size(); ++k) {
    const double n = static_cast<double>(sizes[k]);
    auto lk = torch::log_softmax(l[k], -1);  // the density is invariant to shifting logits
    parts.push_back(std::lgamma(n) + (n - 1.0) * std::log(temperature) +
                    (lk - (temperature + 1.0) * x[k]).sum(-1) -
                    n * torch::logsumexp(lk - temperature * x[k], -1));
  }
  return torch::stack(parts, -1);
}

}  // namespace

Sample squashed_gaussian(const torch::Tensor& mean, const torch::Tensor& log_std,
                         const torch::Tensor& eps) {
  auto u = mean + torch::exp(log_std) * eps;
  auto per_dim = gaussian_log_prob(mean, log_std, u) - log_tanh_jacobian(u);
  return {torch::tanh(u), per_dim.sum(-1), per_dim, {}};
}

torch::Tensor squashed_gaussian_log_prob(const torch::Tensor& mean, const torch::Tensor& log_std,
                                         const torch::Tensor& u) {
  return (gaussian_log_prob(mean, log_std, u) - log_tanh_jacobian(u)).sum(-1);
}

Sample relaxed_categorical(const torch::Tensor& logits, const torch::Tensor& gumbel,
                           const std::vector<std::int64_t>& sizes, double temperature) {
  auto log_y = torch::cat(
      [&] {
        std::vector<torch::Tensor> parts;
        auto l = logits.split_with_sizes(sizes, -1);
        auto g = gumbel.split_with_sizes(sizes, -1);
        for (std::size_t k = 0; k < sizes.size(); ++k)
          parts.push_back(torch::log_softmax((l[k] + g[k]) / temperature, -1));
        return parts;
      }(),
      -1);
  auto per_factor = relaxed_factor_log_prob(logits, log_y, sizes, temperature);
  return {torch::exp(log_y), per_factor.sum(-1), per_factor, {}};
}

torch::Tensor relaxed_categorical_log_prob(const torch::Tensor& logits, const torch::Tensor& log_y,
                                           const std::vector<std::int64_t>& sizes,
                                           double temperature) {
  return relaxed_factor_log_prob(logits, log_y, sizes, temperature).sum(-1);
}

Sample straight_through_categorical(const torch::Tensor& logits, const torch::Tensor& gumbel,
                                    const std::vector<std::int64_t>& sizes, double temperature) {
  auto soft = relaxed_categorical(logits, gumbel, sizes, temperature).action;
  // hard + (soft - soft) is exactly hard in the forward pass; the gradient is soft's.
  auto hard = categorical_mode(soft.detach(), sizes);
  auto per_factor = categorical_neg_entropy(logits, sizes);
  return {hard + (soft - soft.detach()), per_factor.sum(-1), per_factor, {}};
}

Sample one_hot_categorical(const torch::Tensor& logits, const torch::Tensor& gumbel,
                           const std::vector<std::int64_t>& sizes, double temperature) {
  auto soft = relaxed_categorical(logits, gumbel, sizes, temperature).action;
  auto per_factor = categorical_neg_entropy(logits, sizes);
  return {categorical_mode(soft.detach(), sizes), per_factor.sum(-1), per_factor, soft};
}

torch::Tensor categorical_neg_entropy(const torch::Tensor& logits,
                                      const std::vector<std::int64_t>& sizes) {
  std::vector<torch::Tensor> parts;
  for (const auto& l : logits.split_with_sizes(sizes, -1)) {
    auto log_p = torch::log_softmax(l, -1);
    parts.push_back((torch::exp(log_p) * log_p).sum(-1));
  }
  return torch::stack(parts, -1);
}

torch::Tensor squashed_gaussian_mode(const torch::Tensor& mean) { return torch::tanh(mean); }

torch::Tensor categorical_mode(const torch::Tensor& logits, const std::vector<std::int64_t>& sizes) {
  std::vector<torch::Tensor> parts;
  for (const auto& l : logits.split_with_sizes(sizes, -1))
    parts.push_back(torch::one_hot(l.argmax(-1), l.size(-1)).to(logits.dtype()));
  return torch::cat(parts, -1);
}

torch::Tensor gumbel_noise(at::IntArrayRef shape) {
  auto u = torch::rand(shape).clamp(1e-10, 1.0 - 1e-7);
  return -torch::log(-torch::log(u));
}

}  // namespace apsolve::apac
