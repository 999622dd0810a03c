#include "apsolve/simulation.hpp"
#include "apsolve/table_layout.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include <fmt/format.h>

#include "apsolve/properties.hpp"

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

void ReturnHistogram::add(double x) {
  if (!std::isfinite(x)) return;
  min_ = count_ == 0 ? x : std::min(min_, x), max_ = count_ == 0 ? x : std::max(max_, x);
  ++count_;
  if (counts_.empty()) {
    buffer_.push_back(x);
    if (buffer_.size() == kBuffered) freeze();
    return;
  }
  place(x);
}

void ReturnHistogram::freeze() {
  const double lo = *std::min_element(buffer_.begin(), buffer_.end());
  const double hi = *std::max_element(buffer_.begin(), buffer_.end());
  origin_ = lo;
  // All equal: a width that still separates what comes later; else a hair over the range so
  // that the largest return falls inside the last bin.
  width_ = hi > lo ? (hi - lo) / kBins * (1 + 1e-9) : std::max(std::abs(lo), 1.0) * 1e-9;
  counts_.assign(kBins, 0);
  for (double x : buffer_) place(x);
  buffer_.clear();
  buffer_.shrink_to_fit();
}

void ReturnHistogram::place(double x) {
  while (x < origin_) {  // merge pairs into the upper half: the range doubles to the left
    for (std::uint32_t i = kBins; i-- > kBins / 2;)  // downwards: each pair is read before it is written
      counts_[i] = counts_[2 * (i - kBins / 2)] + counts_[2 * (i - kBins / 2) + 1];
    std::fill(counts_.begin(), counts_.begin() + kBins / 2, 0);
    origin_ -= kBins * width_, width_ *= 2;
  }
  while (x >= origin_ + kBins * width_) {  // merge pairs into the lower half: to the right
    for (std::uint32_t i = 0; i < kBins / 2; ++i) counts_[i] = counts_[2 * i] + counts_[2 * i + 1];
    std::fill(counts_.begin() + kBins / 2, counts_.end(), 0);
    width_ *= 2;
  }
  ++counts_[std::min<std::uint64_t>(kBins - 1, static_cast<std::uint64_t>((x - origin_) / width_))];
}

std::vector<ReturnHistogram::Bin> ReturnHistogram::bins() const {
  if (counts_.empty() && !buffer_.empty()) {  // not frozen yet: bin a copy of what was seen
    ReturnHistogram h = *this;
    h.freeze();
    return h.bins();
  }
  std::vector<Bin> out;
  std::uint32_t first = kBins, last = 0;
  for (std::uint32_t i = 0; i < counts_.size(); ++i)
    if (counts_[i]) first = std::min(first, i), last = i;
  for (std::uint32_t i = first; i <= last && first < kBins; ++i)
    out.push_back({origin_ + width_ * i, origin_ + width_ * (i + 1), counts_[i]});
  return out;
}

SimulationVerdict simulation_verdict(const SimulationResult& r, double exact, double bound) {
  // Rounding: a deterministic chain that earns max R from step H on sits on the upper edge.
  bound += 1e-12 * std::max(1.0, std::abs(exact));
  if (!(exact >= r.ci_low + r.bias_low - bound && exact <= r.ci_high + r.bias_high + bound))
    return SimulationVerdict::disagrees;
  // Inside the interval without the bias, or the bias too small to matter: the simulation
  // confirms the objective; otherwise the horizon cannot tell.
  const bool plain = exact >= r.ci_low - bound && exact <= r.ci_high + bound;
  return plain || r.bias_high - r.bias_low <= r.ci_high - r.ci_low ? SimulationVerdict::agrees
                                                                   : SimulationVerdict::inconclusive;
}

SimulationResult simulate(const Model& model, const PeriodicPolicy& policy,
                          const SimulationOptions& options) {
  if (options.episodes > 0 && options.horizon > kMaxSimulationSteps / options.episodes)
    throw std::invalid_argument(fmt::format(
        "{} episodes x {} steps is more than the {} steps a simulation may take", options.episodes,
        options.horizon, kMaxSimulationSteps));
  // Under a mask the stored actions must be executable (an unavailable row has no successor).
  if (model.has_mask()) TableLayout(model.schedule, model.num_states()).check(policy, true, &model);
  std::mt19937_64 rng(options.seed);
  const Schedule& sc = model.schedule;
  const double gamma = model.discount;
  double sum = 0.0, sum_sq = 0.0, min_r = INFINITY, max_r = -INFINITY;
  for (double r : model.reward) min_r = std::min(min_r, r), max_r = std::max(max_r, r);
  if (model.reward.empty()) min_r = max_r = 0.0;
  auto stopped = [&] { return options.stop && options.stop->load(std::memory_order_relaxed); };
  SimulationResult res;
  std::uint64_t done = 0;
  for (std::uint64_t e = 0; e < options.episodes && !res.interrupted; ++e) {
    if (stopped()) {
      res.interrupted = true;
      break;
    }
    std::uint32_t s = sample_state(model.initial, rng);
    std::uint32_t abar = static_cast<std::uint32_t>(rng() % sc.num_actions());
    double ret = 0.0, disc = 1.0;
    for (std::uint64_t t = 0; t < options.horizon; ++t) {
      if ((t & 4095) == 4095 && stopped()) {
        res.interrupted = true;
        break;
      }
      const std::uint32_t a = policy.act(sc, static_cast<std::uint32_t>(t % sc.period()), abar, s);
      const std::uint64_t r = model.row(s, a);
      ret += disc * model.reward[r];
      disc *= gamma;
      s = sample_successor(model.transitions, r, rng);
      abar = a;
    }
    if (res.interrupted) break;  // a cut episode is no sample of the return
    sum += ret, sum_sq += ret * ret;
    res.returns.add(ret);
    ++done;
  }
  res.episodes = done, res.horizon = options.horizon;
  const double n = double(done);
  res.mean = n > 0 ? sum / n : 0.0;
  const double var = n > 1 ? std::max(0.0, (sum_sq - n * res.mean * res.mean) / (n - 1)) : 0.0;
  res.std_error = n > 0 ? std::sqrt(var / n) : 0.0;
  const double tail = std::pow(gamma, double(options.horizon)) / (1.0 - gamma);
  res.truncation_bound = tail * std::max(std::abs(min_r), std::abs(max_r));
  res.bias_low = tail * min_r, res.bias_high = tail * max_r;
  res.ci_low = res.mean - 1.96 * res.std_error;
  res.ci_high = res.mean + 1.96 * res.std_error;
  return res;
}

namespace {
// States from which the goal can be reached through `hold` states under some joint action: a
// superset of what any c-persistent policy reaches, so outside it the goal is never reached.
std::vector<char> goal_reachable(const Model& model, const std::vector<char>& goal, const std::vector<char>& hold) {
  const std::uint32_t S = model.num_states(), A = model.num_actions();
  const TransitionMatrix& P = model.transitions;
  std::vector<char> can(goal);
  for (bool grew = true; grew;) {  // a fixed point over the rows; the models simulated are small enough
    grew = false;
    for (std::uint32_t s = 0; s < S; ++s) {
      if (can[s] || !hold[s]) continue;
      for (std::uint32_t a = 0; a < A && !can[s]; ++a) {
        const std::uint64_t r = model.row(s, a);
        for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j)
          if (P.value()[j] > 0 && can[P.column()[j]]) { can[s] = 1, grew = true; break; }
      }
    }
  }
  return can;
}
}  // namespace

SimulationResult simulate_property(const Model& model, const Property& prop, const PeriodicPolicy& policy,
                                   const StepPolicy& steps, const SimulationOptions& options) {
  const bool bounded = prop.bounded();
  const std::uint64_t H = bounded ? *prop.step_bound : options.horizon;
  if (bounded && steps.steps() < H)
    throw std::invalid_argument(fmt::format("the property has {} steps but the policy {} decision rules", H,
                                            steps.steps()));
  // Under a mask the rules executed must be too (an unavailable row has no successor).
  if (model.has_mask()) {
    const TableLayout layout(model.schedule, model.num_states());
    if (!bounded) layout.check(policy, true, &model);
    for (std::uint64_t i = 0; bounded && i < H; ++i)
      layout.check_rule(static_cast<std::uint32_t>(i % model.period()), steps.actions[i], true, &model);
  }
  if (options.episodes > 0 && H > kMaxSimulationSteps / options.episodes)
    throw std::invalid_argument(fmt::format(
        "{} episodes x {} steps is more than the {} steps a simulation may take", options.episodes, H,
        kMaxSimulationSteps));
  const Schedule& sc = model.schedule;
  const bool reward = prop.measure == Measure::reward;
  const std::vector<char> goal = satisfying_states(model, prop.goal), hold = satisfying_states(model, prop.hold);
  const bool reaching = prop.path == PathOperator::eventually || prop.path == PathOperator::until;
  const std::vector<char> can = reaching ? goal_reachable(model, goal, hold) : std::vector<char>{};
  std::mt19937_64 rng(options.seed);
  auto stopped = [&] { return options.stop && options.stop->load(std::memory_order_relaxed); };
  SimulationResult res;
  double sum = 0.0, sum_sq = 0.0;
  std::uint64_t done = 0, undecided = 0;
  for (std::uint64_t e = 0; e < options.episodes; ++e) {
    if (stopped()) { res.interrupted = true; break; }
    std::uint32_t s = sample_state(model.initial, rng), abar = 0;  // X_0 = 1: abar is not read at phase 0
    double ret = 0.0;
    bool decided = !reaching;  // C<=k and LRA: every episode is a full sample
    std::uint64_t i = 0;
    for (; i < H; ++i) {
      if ((i & 4095) == 4095 && stopped()) { res.interrupted = true; break; }
      if (reaching) {
        if (goal[s]) { ret += reward ? 0.0 : 1.0, decided = true; break; }
        if (!hold[s] || !can[s]) {  // P: 0; R: the goal is never reached, the reward is infinite
          decided = true, undecided += reward;
          break;
        }
      }
      const auto t = static_cast<std::uint32_t>(i % sc.period());
      const std::uint32_t a = bounded ? steps.actions[i][std::uint64_t{s} * sc.fixed_count(t) + sc.fixed_part(t, abar)]
                                      : policy.act(sc, t, abar, s);
      const std::uint64_t r = model.row(s, a);
      if (reward) ret += model.reward[r];
      s = sample_successor(model.transitions, r, rng);
      abar = a;
    }
    if (res.interrupted) break;
    if (reaching && i == H && !decided) {  // the horizon (or the bound k) is reached
      if (goal[s]) ret += reward ? 0.0 : 1.0;
      else if (!bounded) ++undecided;
    }
    if (prop.path == PathOperator::long_run) ret /= double(H);
    sum += ret, sum_sq += ret * ret;
    res.returns.add(ret);
    ++done;
  }
  res.episodes = done, res.horizon = H;
  const double n = double(done);
  res.mean = n > 0 ? sum / n : 0.0;
  const double var = n > 1 ? std::max(0.0, (sum_sq - n * res.mean * res.mean) / (n - 1)) : 0.0;
  res.std_error = n > 0 ? std::sqrt(var / n) : 0.0;
  res.ci_low = res.mean - 1.96 * res.std_error;
  res.ci_high = res.mean + 1.96 * res.std_error;
  res.undecided = n > 0 ? double(undecided) / n : 0.0;
  if (!bounded) {
    if (prop.path == PathOperator::long_run) res.bias_low = -INFINITY, res.bias_high = INFINITY;
    else if (reward) res.bias_high = undecided > 0 ? INFINITY : 0.0;  // the reward still to come
    else res.bias_high = res.undecided;                               // the undecided ones may reach it
  }
  res.truncation_bound = std::max(std::abs(res.bias_low), std::abs(res.bias_high));
  return res;
}

SimulationVerdict property_simulation_verdict(const SimulationResult& r, double lower, double upper) {
  if (std::isinf(lower)) return r.undecided > 0 ? SimulationVerdict::agrees : SimulationVerdict::inconclusive;
  return simulation_verdict(r, lower + 0.5 * (upper - lower), 0.5 * (upper - lower));
}

}  // namespace apsolve
