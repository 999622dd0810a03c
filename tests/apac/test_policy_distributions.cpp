// Log-densities of the tanh-squashed Gaussian and the relaxed categorical (Concrete): they
// integrate to 1, agree with closed forms, and the samples follow the reparameterisation.
#include "apac_testing.hpp"

#include <cmath>

#include "apsolve/apac/distributions.hpp"

using namespace apsolve::apac;

namespace {
torch::Tensor d(std::initializer_list<double> v) {
  return torch::tensor(std::vector<double>(v), torch::kDouble);
}
}  // namespace

TEST_SUITE("policy_distributions") {
  TEST_CASE("squashed Gaussian: change of variables, integral 1, finite tails") {
    const double mean = 0.3, log_std = -0.5, sd = std::exp(log_std);
    // Against the naive formula log N(u) - log(1 - tanh(u)^2) where that is accurate.
    for (double u : {-2.0, -0.4, 0.0, 0.7, 1.9}) {
      const double z = (u - mean) / sd;
      const double naive = -0.5 * z * z - log_std - 0.5 * std::log(2 * M_PI) -
                           std::log(1 - std::tanh(u) * std::tanh(u));
      auto lp = squashed_gaussian_log_prob(d({mean}), d({log_std}), d({u}));
      CHECK(lp.item<double>() == doctest::Approx(naive).epsilon(1e-12));
    }
    // The density of a = tanh(u) on (-1,1) integrates to 1 (in u: p(a) da = p(a(u)) a'(u) du).
    const double h = 1e-4;
    auto u_grid = torch::arange(-12.0, 12.0, h, torch::kDouble).unsqueeze(1);
    auto n = u_grid.size(0);
    auto lp_grid = squashed_gaussian_log_prob(torch::full({n, 1}, mean, torch::kDouble),
                                              torch::full({n, 1}, log_std, torch::kDouble), u_grid);
    auto a_prime = 1 - torch::tanh(u_grid.squeeze(1)).pow(2);
    const double integral = (torch::exp(lp_grid) * a_prime).sum().item<double>() * h;
    CHECK(integral == doctest::Approx(1.0).epsilon(1e-6));
    // Where 1 - tanh^2 underflows the Jacobian term is still exact: log 4 - 2|u| - 2 log(1+e^-2|u|).
    const double u = 30.0, z = (u - mean) / sd;
    const double exact = -0.5 * z * z - log_std - 0.5 * std::log(2 * M_PI) -
                         (std::log(4.0) - 2 * u - 2 * std::log1p(std::exp(-2 * u)));
    auto lp = squashed_gaussian_log_prob(d({mean}), d({log_std}), d({u})).item<double>();
    CHECK(std::isfinite(lp));
    CHECK(lp == doctest::Approx(exact).epsilon(1e-12));
    // Two dimensions: the log-densities add.
    auto two = squashed_gaussian_log_prob(d({0.1, -0.2}), d({0.0, -1.0}), d({0.5, 0.25}));
    auto one_a = squashed_gaussian_log_prob(d({0.1}), d({0.0}), d({0.5}));
    auto one_b = squashed_gaussian_log_prob(d({-0.2}), d({-1.0}), d({0.25}));
    CHECK(two.item<double>() == doctest::Approx((one_a + one_b).item<double>()));
  }

  TEST_CASE("squashed Gaussian sample: a = tanh(mean + std * eps) with its density") {
    auto mean = d({0.2, -1.0}), log_std = d({-1.0, 0.5}), eps = d({0.7, -0.3});
    auto s = squashed_gaussian(mean, log_std, eps);
    const double u0 = 0.2 + std::exp(-1.0) * 0.7, u1 = -1.0 + std::exp(0.5) * -0.3;
    CHECK(s.action[0].item<double>() == doctest::Approx(std::tanh(u0)));
    CHECK(s.action[1].item<double>() == doctest::Approx(std::tanh(u1)));
    CHECK(s.log_prob.item<double>() ==
          doctest::Approx(squashed_gaussian_log_prob(mean, log_std, d({u0, u1})).item<double>()));
    CHECK(torch::allclose(squashed_gaussian_mode(mean), torch::tanh(mean)));
  }

  TEST_CASE("relaxed categorical: the binary Concrete closed form and integral 1") {
    for (double temperature : {0.1, 0.5, 1.0}) {
      const double l1 = 0.4, l2 = -0.3, alpha = std::exp(l1 - l2);
      // Closed form of the binary Concrete density of y1 (Maddison et al. 2017, Sec. 3.3).
      for (double y : {0.01, 0.3, 0.5, 0.9, 0.999}) {
        const double lam = temperature;
        const double closed = std::log(lam * alpha * std::pow(y, -lam - 1) * std::pow(1 - y, -lam - 1)) -
                              2 * std::log(alpha * std::pow(y, -lam) + std::pow(1 - y, -lam));
        auto lp = relaxed_categorical_log_prob(d({l1, l2}), d({std::log(y), std::log1p(-y)}), {2},
                                               temperature);
        CHECK(lp.item<double>() == doctest::Approx(closed).epsilon(1e-10));
      }
      // Integral over the simplex in logit coordinates z: y1 = sigmoid(z), dy1 = y1 y2 dz.
      // z = (l1 - l2 + logistic noise) / temperature: +-25/temperature leaves e^-25 outside.
      const double h = 1e-3, span = 25.0 / temperature;
      auto z = torch::arange(-span, span, h, torch::kDouble);
      auto x = torch::stack({-torch::log1p(torch::exp(-z)), -torch::log1p(torch::exp(z))}, 1);
      auto lp = relaxed_categorical_log_prob(d({l1, l2}).expand({z.size(0), 2}), x, {2}, temperature);
      const double integral = torch::exp(lp + x.sum(1)).sum().item<double>() * h;
      CHECK(integral == doctest::Approx(1.0).epsilon(1e-5));
    }
  }

  TEST_CASE("relaxed categorical sample: Gumbel-softmax per slice, argmax frequencies = softmax") {
    auto logits = d({0.5, -0.5, 1.0, 2.0, 0.0});  // slices of 3 and 2
    auto g = d({0.1, 0.2, -0.3, 0.0, 0.4});
    auto s = relaxed_categorical(logits, g, {3, 2}, 0.1);
    auto first = torch::softmax((logits.narrow(0, 0, 3) + g.narrow(0, 0, 3)) / 0.1, 0);
    auto second = torch::softmax((logits.narrow(0, 3, 2) + g.narrow(0, 3, 2)) / 0.1, 0);
    CHECK(torch::allclose(s.action, torch::cat({first, second})));
    CHECK(s.log_prob.item<double>() ==
          doctest::Approx(relaxed_categorical_log_prob(logits, torch::log(s.action), {3, 2}, 0.1)
                              .item<double>())
              .epsilon(1e-9));
    torch::manual_seed(4);
    const int n = 40000;
    auto many = relaxed_categorical(logits.expand({n, 5}), gumbel_noise({n, 5}).to(torch::kDouble),
                                    {3, 2}, 0.1);
    auto hard = categorical_mode(many.action, {3, 2});
    auto freq = hard.mean(0);
    auto p = torch::cat({torch::softmax(logits.narrow(0, 0, 3), 0), torch::softmax(logits.narrow(0, 3, 2), 0)});
    for (int i = 0; i < 5; ++i)
      CHECK(std::abs(freq[i].item<double>() - p[i].item<double>()) < 0.01);  // 4 sd
    CHECK(torch::equal(categorical_mode(logits, {3, 2}), d({0, 0, 1, 1, 0})));
  }

  TEST_CASE("straight-through categorical: exact one-hots, the relaxed gradient, -H(pi)") {
    auto logits = d({0.5, -0.5, 1.0, 2.0, 0.0}).requires_grad_(true);  // slices of 3 and 2
    auto g = d({0.1, 0.2, -0.3, 0.0, 0.4});
    auto s = straight_through_categorical(logits, g, {3, 2}, 0.1);
    // The forward value is exactly the one-hot argmax of logits + g per slice.
    CHECK(torch::equal(s.action.detach(), categorical_mode(logits.detach() + g, {3, 2})));
    CHECK(torch::equal(s.action.detach(), d({0, 0, 1, 1, 0})));
    // The entropy term: sum_i p_i log p_i per slice, by hand.
    const double l[5] = {0.5, -0.5, 1.0, 2.0, 0.0};
    double neg_h[2] = {0.0, 0.0};
    for (int k = 0, b = 0; k < 2; b += (k == 0 ? 3 : 2), ++k) {
      const int n = k == 0 ? 3 : 2;
      double z = 0.0;
      for (int i = 0; i < n; ++i) z += std::exp(l[b + i]);
      for (int i = 0; i < n; ++i) {
        const double p = std::exp(l[b + i]) / z;
        neg_h[k] += p * std::log(p);
      }
    }
    REQUIRE(s.factor_log_prob.sizes() == torch::IntArrayRef({2}));
    CHECK(s.factor_log_prob[0].item<double>() == doctest::Approx(neg_h[0]).epsilon(1e-12));
    CHECK(s.factor_log_prob[1].item<double>() == doctest::Approx(neg_h[1]).epsilon(1e-12));
    CHECK(s.log_prob.item<double>() == doctest::Approx(neg_h[0] + neg_h[1]).epsilon(1e-12));
    CHECK(torch::allclose(categorical_neg_entropy(logits.detach(), {3, 2}), d({neg_h[0], neg_h[1]})));
    // The action's gradient is the relaxed sample's.
    auto w = d({0.3, -1.0, 2.0, 0.5, -0.7});
    auto grad_st = torch::autograd::grad({(s.action * w).sum()}, {logits})[0];
    auto soft = relaxed_categorical(logits, g, {3, 2}, 0.1).action;
    auto grad_soft = torch::autograd::grad({(soft * w).sum()}, {logits})[0];
    CHECK(torch::allclose(grad_st, grad_soft, 1e-12, 1e-12));
    CHECK(grad_st.abs().sum().item<double>() > 0.0);
    // Many samples: every one an exact one-hot, argmax frequencies = softmax.
    torch::manual_seed(5);
    const int n = 40000;
    auto many = straight_through_categorical(logits.detach().expand({n, 5}),
                                             gumbel_noise({n, 5}).to(torch::kDouble), {3, 2}, 0.1);
    auto a = many.action.detach();
    CHECK(torch::equal(a * a, a));  // every entry 0 or 1
    CHECK(torch::equal(a.narrow(1, 0, 3).sum(1), torch::ones({n}, torch::kDouble)));
    CHECK(torch::equal(a.narrow(1, 3, 2).sum(1), torch::ones({n}, torch::kDouble)));
    auto freq = a.mean(0);
    auto p = torch::cat({torch::softmax(logits.detach().narrow(0, 0, 3), 0),
                         torch::softmax(logits.detach().narrow(0, 3, 2), 0)});
    for (int i = 0; i < 5; ++i) CHECK(std::abs(freq[i].item<double>() - p[i].item<double>()) < 0.01);
  }

  TEST_CASE("per-factor log-probabilities add up to the sample's") {
    auto mean = d({0.2, -1.0, 0.4}), log_std = d({-1.0, 0.5, 0.0}), eps = d({0.7, -0.3, 1.1});
    auto gs = squashed_gaussian(mean, log_std, eps);
    REQUIRE(gs.factor_log_prob.sizes() == torch::IntArrayRef({3}));
    for (int i = 0; i < 3; ++i) {
      const double u = mean[i].item<double>() + std::exp(log_std[i].item<double>()) * eps[i].item<double>();
      CHECK(gs.factor_log_prob[i].item<double>() ==
            doctest::Approx(squashed_gaussian_log_prob(mean.narrow(0, i, 1), log_std.narrow(0, i, 1),
                                                       d({u})).item<double>()).epsilon(1e-12));
    }
    auto logits = d({0.5, -0.5, 1.0, 2.0, 0.0}), g = d({0.1, 0.2, -0.3, 0.0, 0.4});
    auto rs = relaxed_categorical(logits, g, {3, 2}, 0.5);
    auto x = torch::log(rs.action);
    CHECK(rs.factor_log_prob[0].item<double>() ==
          doctest::Approx(relaxed_categorical_log_prob(logits.narrow(0, 0, 3), x.narrow(0, 0, 3), {3}, 0.5)
                              .item<double>()).epsilon(1e-9));
    CHECK(rs.factor_log_prob[1].item<double>() ==
          doctest::Approx(relaxed_categorical_log_prob(logits.narrow(0, 3, 2), x.narrow(0, 3, 2), {2}, 0.5)
                              .item<double>()).epsilon(1e-9));
    CHECK(rs.log_prob.item<double>() == doctest::Approx(rs.factor_log_prob.sum().item<double>()));
  }

  TEST_CASE("one-hot categorical: the straight-through action, the relaxed sample beside it") {
    auto logits = d({0.5, -0.5, 1.0, 2.0, 0.0}).requires_grad_(true);
    auto g = d({0.3, -0.2, 0.1, -1.0, 0.4});
    auto oh = one_hot_categorical(logits, g, {3, 2}, 0.1);
    auto st = straight_through_categorical(logits, g, {3, 2}, 0.1);
    auto rel = relaxed_categorical(logits, g, {3, 2}, 0.1);
    CHECK(torch::equal(oh.action, st.action.detach()));
    CHECK_FALSE(oh.action.requires_grad());  // the gradient goes through `relaxed` only
    REQUIRE(oh.relaxed.defined());
    CHECK(torch::allclose(oh.relaxed, rel.action));
    CHECK(oh.relaxed.requires_grad());
    CHECK(torch::allclose(oh.log_prob, st.log_prob));
    CHECK_FALSE(st.relaxed.defined());
  }
}
