// The portfolio family: m assets rebalanced at different frequencies (the paper's opening
// example: stock weekly, real estate monthly). docs/generators.md has the full model.
//
// State (r_1..r_m, d): market regime r_k in 0..R-1 of each asset and drawdown bucket d in
// 0..D-1 (0 = at the high-water mark), index = (mixed radix of r, r_1 first) * D + d.
// Factor k: allocation level l_k in 0..n-1, weight w_k = l_k / ((n-1) m); the rest is cash.
//   regimes: with prob. 1-stay one asset (uniform) moves one regime up or down (1/2 each);
//            a move past the ends is a stay. At most one switch per step keeps the row
//            sparse (<= 2m+1 regime successors instead of 3^m).
//   drawdown: q = move_rate * sum_k w_k sigma_k / max sigma; bias b = tilt * mean / M with
//            mean = mu_p / sum_k w_k and M = max(|return_low|, |return_high|);
//            d-1 (recover) w.p. q(1+b)/2, d+1 (deeper) w.p. q(1-b)/2, else stays; the
//            ends fold into the stay. Regime and drawdown moves are independent.
//   reward:  mu_p - risk_aversion * sum_k w_k^2 sigma_k^2 - drawdown_penalty * d,
//            mu_p = sum_k w_k mu(r_k), mu(r) linear from return_low (r=0) to return_high.
// No transaction cost: R(s,a) cannot see the previous allocation (it is not in the state);
// the persistence constraint itself is what limits rebalancing.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

#include "common.hpp"

namespace apsolve {

namespace {

struct Validated {
  std::uint32_t m = 0;
  std::vector<double> volatility;
};

Validated validate(const PortfolioOptions& o) {
  using detail::require;
  Validated v;
  require(!o.persistence.empty(), "portfolio: --persistence needs one value per asset");
  v.m = static_cast<std::uint32_t>(o.persistence.size());
  v.volatility = detail::broadcast(o.volatility, v.m, "portfolio: --volatility");
  require(o.levels >= 1 && o.regimes >= 1 && o.drawdown >= 1,
          "portfolio: --levels, --regimes and --drawdown must be at least 1");
  for (double s : v.volatility)
    require(std::isfinite(s) && s > 0.0, "portfolio: --volatility values must be positive");
  require(o.regime_stay > 0.0 && o.regime_stay < 1.0, "portfolio: --regime-stay must be in (0, 1)");
  require(
      std::isfinite(o.return_low) && std::isfinite(o.return_high) && o.return_low <= o.return_high,
      "portfolio: need finite --return-low <= --return-high");
  require(std::isfinite(o.risk_aversion) && o.risk_aversion >= 0.0,
          "portfolio: --risk-aversion must be >= 0");
  require(std::isfinite(o.drawdown_penalty), "portfolio: --drawdown-penalty must be finite");
  require(o.move_rate > 0.0 && o.move_rate < 1.0, "portfolio: --move-rate must be in (0, 1)");
  require(o.tilt >= 0.0 && o.tilt < 1.0, "portfolio: --tilt must be in [0, 1)");
  require(o.discount >= 0.0 && o.discount < 1.0, "portfolio: --discount must be in [0, 1)");
  return v;
}

std::uint64_t pow_sat(std::uint64_t base, std::uint64_t exp) {
  std::uint64_t r = 1;
  while (exp--) r = mul_sat(r, base);
  return r;
}

}  // namespace

ModelSize portfolio_size(const PortfolioOptions& o) {
  const Validated v = validate(o);
  const std::uint64_t m = v.m, R = o.regimes, D = o.drawdown;
  const Schedule schedule(std::vector<std::uint32_t>(m, o.levels), o.persistence);
  ModelSize size;
  size.actions = schedule.num_actions();
  size.states = mul_sat(pow_sat(R, m), D);
  size.pairs = mul_sat(size.states, size.actions);
  // Sum over regime tuples of their successor counts: R^m stays plus, per asset, 2R-2
  // possible moves over its R values times R^(m-1) for the others.
  const std::uint64_t regime_sum =
      add_sat(pow_sat(R, m), mul_sat(mul_sat(2 * m, R - 1), pow_sat(R, m - 1)));
  // Sum over (d, a) of drawdown successor counts: 3D-2 for each invested allocation, 1 per
  // bucket for the all-cash one (it never moves).
  const std::uint64_t drawdown_sum = add_sat(mul_sat(size.actions - 1, 3 * D - 2), D);
  size.nnz = mul_sat(regime_sum, drawdown_sum);
  // Names "r<r_1>-...-<r_m>.d<d>".
  const std::uint64_t length =
      1 + m * detail::decimal_digits(R - 1) + (m - 1) + 2 + detail::decimal_digits(D - 1);
  size.name_bytes = mul_sat(size.states, detail::name_heap_bytes(length));
  return size;
}

void generate_portfolio(const PortfolioOptions& o, ModelSink& sink) {
  const ModelSize size = portfolio_size(o);
  detail::check_counts("portfolio model", size);
  const Validated v = validate(o);
  const std::uint32_t m = v.m, R = o.regimes, D = o.drawdown, n = o.levels;
  const auto A = static_cast<std::uint32_t>(size.actions);
  const auto regime_tuples = static_cast<std::uint32_t>(size.states / D);

  Model model;
  model.name = "portfolio";
  model.description = fmt::format(
      "Portfolio of {} assets rebalanced every {} steps (apgen portfolio): state = market "
      "regime of each asset (0..{}) and drawdown bucket (0..{}); factor k = allocation level "
      "of asset k (0..{}, weight level/({}*{})). Mean return {}..{} %/step by regime, "
      "volatility {} %/step, regime stay {}, risk aversion {}, drawdown penalty {}, move "
      "rate {}, tilt {}. Reward = mean return - risk aversion * variance - drawdown penalty "
      "* bucket. See docs/generators.md.",
      m, fmt::join(o.persistence, ","), R - 1, D - 1, n - 1, std::max(n - 1, 1u), m, o.return_low,
      o.return_high, fmt::join(v.volatility, ","), o.regime_stay, o.risk_aversion,
      o.drawdown_penalty, o.move_rate, o.tilt);
  model.discount = o.discount;
  for (std::uint32_t k = 0; k < m; ++k)
    model.factors.push_back(
        detail::make_factor(fmt::format("asset{}", k + 1), n, o.persistence[k]));
  model.rebuild_schedule();

  // Per-regime mean return, per-level weight, and the regime index stride of each asset.
  std::vector<double> mu(R), weight(n);
  for (std::uint32_t r = 0; r < R; ++r)
    mu[r] = R == 1 ? (o.return_low + o.return_high) / 2
                   : o.return_low + (o.return_high - o.return_low) * r / (R - 1);
  for (std::uint32_t l = 0; l < n; ++l) weight[l] = n == 1 ? 0.0 : double(l) / (n - 1) / m;
  std::vector<std::uint32_t> stride(m, 1);
  for (std::uint32_t k = m - 1; k-- > 0;) stride[k] = stride[k + 1] * R;
  const double sigma_max = *std::max_element(v.volatility.begin(), v.volatility.end());
  const double mu_max = std::max(std::abs(o.return_low), std::abs(o.return_high));

  std::vector<std::uint32_t> regime(m), level(m);
  // The names and the initial distribution first: the header holds them.
  model.states.reserve(size.states);
  for (std::uint32_t rt = 0; rt < regime_tuples; ++rt) {
    for (std::uint32_t k = 0; k < m; ++k) regime[k] = rt / stride[k] % R;
    for (std::uint32_t d = 0; d < D; ++d)
      model.states.push_back(fmt::format("r{}.d{}", fmt::join(regime, "-"), d));
  }
  // Start at the high-water mark, regime unknown: uniform over regime tuples with d = 0.
  model.initial.assign(size.states, 0.0);
  for (std::uint32_t rt = 0; rt < regime_tuples; ++rt)
    model.initial[std::uint64_t{rt} * D] = 1.0 / regime_tuples;
  sink.begin(model, size);

  std::vector<std::uint32_t> cols;
  std::vector<double> probs;
  std::vector<std::pair<std::uint32_t, double>> next_regime;  // (regime tuple, prob), sorted
  for (std::uint32_t rt = 0; rt < regime_tuples; ++rt) {
    for (std::uint32_t k = 0; k < m; ++k) regime[k] = rt / stride[k] % R;
    next_regime.clear();
    const double move = (1.0 - o.regime_stay) / (2.0 * m);
    double stay = 1.0;
    for (std::uint32_t k = 0; k < m; ++k) {
      if (regime[k] > 0) next_regime.emplace_back(rt - stride[k], move), stay -= move;
      if (regime[k] + 1 < R) next_regime.emplace_back(rt + stride[k], move), stay -= move;
    }
    next_regime.emplace_back(rt, stay);
    std::sort(next_regime.begin(), next_regime.end());

    for (std::uint32_t d = 0; d < D; ++d) {
      for (std::uint32_t a = 0; a < A; ++a) {
        model.schedule.decode(a, level);
        double mean = 0.0, variance = 0.0, exposure = 0.0, vol_exposure = 0.0;
        for (std::uint32_t k = 0; k < m; ++k) {
          const double w = weight[level[k]];
          mean += w * mu[regime[k]];
          variance += w * w * v.volatility[k] * v.volatility[k];
          exposure += w;
          vol_exposure += w * v.volatility[k];
        }
        const double reward = mean - o.risk_aversion * variance - o.drawdown_penalty * d;
        // Drawdown successors (d-1, d, d+1), ends folded into the stay, zeros left out.
        double up = 0.0, down = 0.0;
        if (exposure > 0.0) {
          const double q = o.move_rate * vol_exposure / sigma_max;
          const double bias = mu_max > 0.0 ? o.tilt * (mean / exposure) / mu_max : 0.0;
          up = q * (1.0 + bias) / 2.0;
          down = q * (1.0 - bias) / 2.0;
        }
        const double recover = d > 0 ? up : 0.0, deeper = d + 1 < D ? down : 0.0;
        const double hold = 1.0 - recover - deeper;
        cols.clear(), probs.clear();
        auto entry = [&](std::uint64_t c, double p) {
          cols.push_back(static_cast<std::uint32_t>(c)), probs.push_back(p);
        };
        for (const auto& [r2, pr] : next_regime) {
          const std::uint64_t base = std::uint64_t{r2} * D;
          if (recover > 0.0) entry(base + d - 1, pr * recover);
          entry(base + d, pr * hold);
          if (deeper > 0.0) entry(base + d + 1, pr * deeper);
        }
        sink.add_row(cols, probs, reward);
      }
      sink.end_state();
    }
  }
  sink.finish();
}

Model make_portfolio(const PortfolioOptions& o) {
  detail::check_size("portfolio model", portfolio_size(o), o.memory_limit);
  ModelBuilder b;
  generate_portfolio(o, b);
  return b.take();
}


}  // namespace apsolve
