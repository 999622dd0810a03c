// Seeded random FA-MDPs. The draws come from std::mt19937_64 through uniform_unit and
// uniform_below only, in a fixed order, so a seed names the same model on every platform:
// for each state s, for each joint action a (in index order):
//   1. `successors` distinct columns by Floyd's sampling (one uniform_below per column),
//   2. when there are k > 1 of them, k integer weights w_i = (rng() >> 11) + 1, giving
//      p_i = w_i / sum(w) for the first k-1 (columns sorted first) and 1 - sum for the last,
//   3. the reward reward_min + (reward_max - reward_min) * uniform_unit.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

#include "common.hpp"

namespace apsolve {

namespace {

Schedule validated_schedule(const RandomOptions& o) {
  detail::require(o.states >= 1, "random: --states must be at least 1");
  detail::require(!o.sizes.empty(), "random: --sizes needs at least one factor");
  detail::require(o.sizes.size() == o.persistence.size(),
                  fmt::format("random: {} factor sizes but {} persistences", o.sizes.size(),
                              o.persistence.size()));
  detail::require(o.successors >= 1, "random: --successors must be at least 1");
  detail::require(
      std::isfinite(o.reward_min) && std::isfinite(o.reward_max) && o.reward_min <= o.reward_max,
      "random: need finite --reward-min <= --reward-max");
  detail::require(o.discount >= 0.0 && o.discount < 1.0, "random: --discount must be in [0, 1)");
  return Schedule(o.sizes, o.persistence);  // checks sizes, persistences, |A| and L
}

}  // namespace

ModelSize random_size(const RandomOptions& o) {
  const Schedule schedule = validated_schedule(o);
  ModelSize size;
  size.states = o.states;
  size.actions = schedule.num_actions();
  size.pairs = mul_sat(size.states, size.actions);
  size.nnz = mul_sat(size.pairs, std::min(o.successors, o.states));
  size.name_bytes = 0;  // names "0".."n-1" fit the small-string buffer
  return size;
}

void generate_random(const RandomOptions& o, ModelSink& sink) {
  const ModelSize size = random_size(o);
  detail::check_counts("random model", size);

  Model m;
  m.name = "random";
  const std::uint32_t S = o.states, A = static_cast<std::uint32_t>(size.actions);
  const std::uint32_t k = std::min(o.successors, S);
  m.description = fmt::format(
      "Random FA-MDP (apgen random): seed {}, {} states, factor sizes {}, persistence {}, "
      "{} successors per (s,a), rewards uniform in [{}, {}], initial {}.",
      o.seed, S, fmt::join(o.sizes, ","), fmt::join(o.persistence, ","), k, o.reward_min,
      o.reward_max, o.uniform_initial ? "uniform" : "state 0");
  m.discount = o.discount;
  for (std::size_t f = 0; f < o.sizes.size(); ++f)
    m.factors.push_back(
        detail::make_factor(fmt::format("a{}", f + 1), o.sizes[f], o.persistence[f]));
  m.rebuild_schedule();
  m.initial.assign(S, o.uniform_initial ? 1.0 / S : 0.0);
  if (!o.uniform_initial) m.initial[0] = 1.0;
  sink.begin(m, size);  // states "0".."n-1", not materialised

  std::mt19937_64 rng(o.seed);
  std::vector<char> taken(S, 0);
  std::vector<std::uint32_t> cols;
  std::vector<double> weight(k), prob(k);
  cols.reserve(k);
  const double span = o.reward_max - o.reward_min;
  for (std::uint32_t s = 0; s < S; ++s) {
    for (std::uint32_t a = 0; a < A; ++a) {
      // Floyd: for j = S-k .. S-1 take t in [0, j], or j itself when t is already taken;
      // exactly k draws and k distinct columns, uniform over all k-subsets.
      cols.clear();
      for (std::uint64_t j = S - k; j < S; ++j) {
        auto t = static_cast<std::uint32_t>(uniform_below(rng, j + 1));
        if (taken[t]) t = static_cast<std::uint32_t>(j);
        taken[t] = 1;
        cols.push_back(t);
      }
      for (std::uint32_t c : cols) taken[c] = 0;
      std::sort(cols.begin(), cols.end());
      if (k == 1) {
        prob[0] = 1.0;
      } else {
        double total = 0.0;
        for (double& w : weight) total += (w = static_cast<double>((rng() >> 11) + 1));
        double used = 0.0;
        for (std::uint32_t i = 0; i + 1 < k; ++i) used += (prob[i] = weight[i] / total);
        prob[k - 1] = std::max(0.0, 1.0 - used);
      }
      sink.add_row(cols, prob, o.reward_min + span * uniform_unit(rng));
    }
    sink.end_state();
  }
  sink.finish();
}

Model make_random(const RandomOptions& o) {
  detail::check_size("random model", random_size(o), o.memory_limit);
  ModelBuilder b;
  generate_random(o, b);
  return b.take();
}

}  // namespace apsolve
