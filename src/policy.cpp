#include "apsolve/policy.hpp"

namespace apsolve {

std::uint64_t PeriodicPolicy::bytes() const {
  std::uint64_t b = 0;
  for (const auto& t : actions) b += t.capacity() * 4;
  return b;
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

}  // namespace apsolve
