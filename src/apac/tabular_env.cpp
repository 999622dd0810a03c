#include "apsolve/apac/tabular_env.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace apsolve::apac {
namespace {

ActionSpace space_of(const Model& model) {
  std::vector<ActionFactor> factors;
  for (const auto& f : model.factors) {
    if (f.values.size() < 2)
      throw std::invalid_argument(fmt::format(
          "tabular env: factor '{}' has one value; the networks need at least 2", f.name));
    factors.push_back({f.name, static_cast<std::uint32_t>(f.values.size()), f.persistence});
  }
  return ActionSpace(std::move(factors));
}

std::uint32_t sample(std::mt19937_64& rng, std::span<const std::uint32_t> column,
                     std::span<const double> value) {
  double u = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
  for (std::size_t i = 0; i + 1 < column.size(); ++i) {
    if (u < value[i]) return column[i];
    u -= value[i];
  }
  return column.back();
}

}  // namespace

TabularEnv::TabularEnv(Model model, const TabularEnvOptions& options)
    : model_(std::move(model)), space_(space_of(model_)), digits_(model_.factors.size()) {
  double rmax = 0.0;
  for (double r : model_.reward) rmax = std::max(rmax, std::abs(r));
  const double g = model_.discount;
  if (rmax > 0.0 && g > 0.0) {
    // Smallest H with g^H * rmax / (1 - g) <= tolerance.
    const double h = std::ceil(std::log(options.tail_tolerance * (1.0 - g) / rmax) / std::log(g));
    if (!(h <= options.max_horizon))
      throw std::invalid_argument(fmt::format(
          "tabular env: discount {} needs episodes of {} steps for a tail of {}; the limit is {}",
          g, h, options.tail_tolerance, options.max_horizon));
    horizon_ = std::max<std::uint32_t>(1, static_cast<std::uint32_t>(h));
  }
}

void TabularEnv::observe(std::span<float> observation) const {
  std::fill(observation.begin(), observation.end(), 0.0f);
  observation[state_] = 1.0f;
}

void TabularEnv::reset(std::span<float> observation) {
  double u = std::uniform_real_distribution<double>(0.0, 1.0)(rng_);
  // Walk the cumulative distribution; rounding past the end lands on the last likely state.
  state_ = 0;
  for (std::uint32_t s = 0; s < model_.num_states(); ++s) {
    if (model_.initial[s] <= 0.0) continue;
    state_ = s;
    if (u < model_.initial[s]) break;
    u -= model_.initial[s];
  }
  observe(observation);
}

std::uint32_t TabularEnv::joint_action(std::span<const float> action) const {
  std::vector<std::uint32_t> digits(space_.num_factors());
  for (std::uint32_t k = 0; k < space_.num_factors(); ++k) {
    auto slice = action.subspan(space_.offset(k), space_.slice_width(k));
    digits[k] = static_cast<std::uint32_t>(std::max_element(slice.begin(), slice.end()) -
                                           slice.begin());
  }
  return model_.schedule.encode(digits);
}

StepResult TabularEnv::step(std::span<const float> action, std::span<float> observation) {
  const std::uint64_t row = model_.row(state_, joint_action(action));
  const auto& P = model_.transitions;
  const auto b = P.row_start()[row], e = P.row_start()[row + 1];
  StepResult result{model_.reward[row], false};
  state_ = sample(rng_, std::span(P.column()).subspan(b, e - b), std::span(P.value()).subspan(b, e - b));
  observe(observation);
  return result;
}

}  // namespace apsolve::apac
