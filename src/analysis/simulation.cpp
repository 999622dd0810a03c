#include "apsolve/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace apsolve {

namespace {
// Portable uniform [0,1): the 53 high bits of a 64-bit draw.
double uniform01(std::mt19937_64& rng) { return double(rng() >> 11) * 0x1.0p-53; }

std::uint32_t sample_state(const std::vector<double>& p, std::mt19937_64& rng) {
  double u = uniform01(rng), acc = 0.0;
  for (std::uint32_t s = 0; s < p.size(); ++s)
    if (p[s] > 0 && (acc += p[s]) > u) return s;
  for (std::uint32_t s = static_cast<std::uint32_t>(p.size()); s-- > 0;)
    if (p[s] > 0) return s;  // rounding left u above the total
  return 0;
}

std::uint32_t sample_successor(const TransitionMatrix& P, std::uint64_t r, std::mt19937_64& rng) {
  const double u = uniform01(rng);
  double acc = 0.0;
  const std::uint64_t j0 = P.row_start()[r], j1 = P.row_start()[r + 1];
  for (std::uint64_t j = j0; j < j1; ++j)
    if ((acc += P.value()[j]) > u) return P.column()[j];
  for (std::uint64_t j = j1; j-- > j0;)
    if (P.value()[j] > 0) return P.column()[j];
  return P.column()[j0];
}
}  // namespace

SimulationResult simulate(const Model& model, const PeriodicPolicy& policy,
                          const SimulationOptions& options) {
  std::mt19937_64 rng(options.seed);
  const Schedule& sc = model.schedule;
  const double gamma = model.discount;
  double sum = 0.0, sum_sq = 0.0, max_r = 0.0;
  for (double r : model.reward) max_r = std::max(max_r, std::abs(r));
  for (std::uint64_t e = 0; e < options.episodes; ++e) {
    std::uint32_t s = sample_state(model.initial, rng);
    std::uint32_t abar = static_cast<std::uint32_t>(rng() % sc.num_actions());
    double ret = 0.0, disc = 1.0;
    for (std::uint64_t t = 0; t < options.horizon; ++t) {
      const std::uint32_t a = policy.act(sc, static_cast<std::uint32_t>(t % sc.period()), abar, s);
      const std::uint64_t r = model.row(s, a);
      ret += disc * model.reward[r];
      disc *= gamma;
      s = sample_successor(model.transitions, r, rng);
      abar = a;
    }
    sum += ret, sum_sq += ret * ret;
  }
  SimulationResult res;
  res.episodes = options.episodes, res.horizon = options.horizon;
  const double n = double(options.episodes);
  res.mean = n > 0 ? sum / n : 0.0;
  const double var = n > 1 ? std::max(0.0, (sum_sq - n * res.mean * res.mean) / (n - 1)) : 0.0;
  res.std_error = n > 0 ? std::sqrt(var / n) : 0.0;
  res.truncation_bound = std::pow(gamma, double(options.horizon)) * max_r / (1.0 - gamma);
  res.ci_low = res.mean - 1.96 * res.std_error;
  res.ci_high = res.mean + 1.96 * res.std_error;
  return res;
}

}  // namespace apsolve
