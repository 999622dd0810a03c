// An L-periodic deterministic policy pi = (pi_0, ..., pi_{L-1}), pi_t(abar, s) (Eq. 3).
// pi_t only matters through the fixed part x of abar at phase t (Eq. 4 keeps abar's fixed
// factors), so it is stored per (state, fixed part):
//   actions[t][s * X_t + x] = the joint action executed, Gamma_{t,abar}(pi_t(abar, s)),
// i.e. compose(t, x, f) for the chosen free part f. At phase 0 every factor is free, X_0 = 1.
// TableLayout (apsolve/table_layout.hpp) makes the initial and random policies and checks one.
#pragma once
#include <cstdint>
#include <vector>

#include "apsolve/schedule.hpp"

namespace apsolve {

struct Model;

struct PeriodicPolicy {
  std::vector<std::vector<std::uint32_t>> actions;  // one table per phase

  std::uint32_t period() const { return static_cast<std::uint32_t>(actions.size()); }
  // Execution rule (end of Sec. 3.2, App. D): a_t = Gamma_{t,abar}(pi_{t mod L}(abar, s_t)).
  std::uint32_t act(const Schedule& schedule, std::uint32_t t, std::uint32_t prev,
                    std::uint32_t s) const {
    const std::uint32_t phase = t % period();
    return actions[phase][std::uint64_t{s} * schedule.fixed_count(phase) +
                          schedule.fixed_part(phase, prev)];
  }
  std::uint64_t bytes() const;
};

// One decision rule per step (a step-bounded property): actions[i][s * X_t + x] with
// t = i mod L, the joint action executed at step i (the layout of the table of phase t).
struct StepPolicy {
  std::vector<std::vector<std::uint32_t>> actions;
  std::uint32_t steps() const { return static_cast<std::uint32_t>(actions.size()); }
};

// The c-persistent policy induced by a stationary deterministic policy pi(s) (Sec. 3):
// every phase proposes pi(s) and Gamma keeps the factors that are not free.
PeriodicPolicy stationary_policy(const Schedule& schedule,
                                 const std::vector<std::uint32_t>& action_of_state);
// The same under a model's mask: the entry (t, s, x) is executed_action(model, t, s, x, pi(s))
// (model.hpp), so that no entry takes an unavailable pair; without a mask, the one above.
PeriodicPolicy stationary_policy(const Model& model, const std::vector<std::uint32_t>& action_of_state);

}  // namespace apsolve
