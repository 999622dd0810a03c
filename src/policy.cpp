#include "apsolve/policy.hpp"

#include <stdexcept>

#include <fmt/format.h>

namespace apsolve {

std::uint64_t PeriodicPolicy::bytes() const {
  std::uint64_t b = 0;
  for (const auto& t : actions) b += t.capacity() * 4;
  return b;
}

PeriodicPolicy initial_policy(const Schedule& schedule, std::uint32_t states) {
  PeriodicPolicy pi;
  pi.actions.resize(schedule.period());
  for (std::uint32_t t = 0; t < schedule.period(); ++t) {
    const std::uint32_t X = schedule.fixed_count(t);
    auto& table = pi.actions[t];
    table.resize(std::uint64_t{states} * X);
    for (std::uint32_t x = 0; x < X; ++x) {
      const std::uint32_t a = schedule.compose(t, x, 0);
      for (std::uint64_t s = 0; s < states; ++s) table[s * X + x] = a;
    }
  }
  return pi;
}

PeriodicPolicy stationary_policy(const Schedule& schedule,
                                 const std::vector<std::uint32_t>& action_of_state) {
  PeriodicPolicy pi;
  pi.actions.resize(schedule.period());
  const std::uint64_t S = action_of_state.size();
  for (std::uint32_t t = 0; t < schedule.period(); ++t) {
    const std::uint32_t X = schedule.fixed_count(t);
    auto& table = pi.actions[t];
    table.resize(S * X);
    for (std::uint64_t s = 0; s < S; ++s)
      for (std::uint32_t x = 0; x < X; ++x)
        table[s * X + x] = schedule.compose(t, x, schedule.free_part(t, action_of_state[s]));
  }
  return pi;
}

void check_policy(const Schedule& schedule, std::uint32_t states, const PeriodicPolicy& policy) {
  if (policy.period() != schedule.period())
    throw std::invalid_argument(fmt::format("the policy has {} phases, the period is {}",
                                            policy.period(), schedule.period()));
  for (std::uint32_t t = 0; t < schedule.period(); ++t) {
    const std::uint32_t X = schedule.fixed_count(t);
    const auto& table = policy.actions[t];
    if (table.size() != std::uint64_t{states} * X)
      throw std::invalid_argument(fmt::format("phase {} has {} entries, expected {}", t,
                                              table.size(), std::uint64_t{states} * X));
    for (std::uint64_t i = 0; i < table.size(); ++i) {
      if (table[i] >= schedule.num_actions())
        throw std::invalid_argument(fmt::format("phase {} entry {} is action {}, out of range", t, i, table[i]));
      if (schedule.fixed_part(t, table[i]) != i % X)
        throw std::invalid_argument(fmt::format(
            "phase {} entry {} changes a factor that is not free at that phase", t, i));
    }
  }
}

}  // namespace apsolve
