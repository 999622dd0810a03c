#include "apsolve/policy.hpp"

#include "apsolve/model.hpp"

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

PeriodicPolicy stationary_policy(const Model& model, const std::vector<std::uint32_t>& action_of_state) {
  PeriodicPolicy pi = stationary_policy(model.schedule, action_of_state);
  if (!model.has_mask()) return pi;
  for (std::uint32_t t = 0; t < model.period(); ++t) {
    const std::uint32_t X = model.schedule.fixed_count(t);
    for (std::uint32_t s = 0; s < action_of_state.size(); ++s)
      for (std::uint32_t x = 0; x < X; ++x)
        pi.actions[t][std::uint64_t{s} * X + x] = executed_action(model, t, s, x, action_of_state[s]);
  }
  return pi;
}

}  // namespace apsolve
