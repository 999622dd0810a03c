// Monte Carlo execution of an L-periodic policy exactly as App. D describes: abar starts
// uniformly at random, a_t = Gamma_{t,abar}(pi_{t mod L}(abar, s_t)), then abar <- a_t.
#pragma once
#include <cstdint>

#include "apsolve/model.hpp"
#include "apsolve/policy.hpp"

namespace apsolve {

struct SimulationOptions {
  std::uint64_t episodes = 1000;
  std::uint64_t horizon = 1000;
  std::uint64_t seed = 1;
};

struct SimulationResult {
  double mean = 0.0, std_error = 0.0;  // of the discounted return over the horizon
  double ci_low = 0.0, ci_high = 0.0;  // 95% normal interval
  double truncation_bound = 0.0;       // gamma^H max|R| / (1 - gamma): the horizon's bias
  std::uint64_t episodes = 0, horizon = 0;
};

// Rewards are the expected R(s,a) (fa-mdp/1 folds per-successor rewards into it).
SimulationResult simulate(const Model& model, const PeriodicPolicy& policy,
                          const SimulationOptions& options);

}  // namespace apsolve
