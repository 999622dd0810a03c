// Monte Carlo execution of an L-periodic policy exactly as App. D describes: abar starts
// uniformly at random, a_t = Gamma_{t,abar}(pi_{t mod L}(abar, s_t)), then abar <- a_t.
#pragma once
#include <atomic>
#include <cstdint>
#include <vector>

#include "apsolve/model.hpp"
#include "apsolve/policy.hpp"

namespace apsolve {

// At most this many steps (episodes x horizon) in one simulation: about a few minutes of one
// core at tens of nanoseconds a step. simulate() refuses more (std::invalid_argument).
inline constexpr std::uint64_t kMaxSimulationSteps = 10'000'000'000ull;

struct SimulationOptions {
  std::uint64_t episodes = 1000;
  std::uint64_t horizon = 1000;
  std::uint64_t seed = 1;
  const std::atomic<bool>* stop = nullptr;  // checked before each episode and every 4096 steps
};

// The distribution of the episodes' returns in fixed memory, whatever their number: the first
// kBuffered returns are kept, then counted in kBins equal bins over their range; a later return
// outside it merges the bins pairwise (the width doubles, the range grows to the left or the
// right) until it fits, so every count stays exact.
class ReturnHistogram {
public:
  static constexpr std::uint32_t kBins = 64, kBuffered = 256;
  struct Bin {
    double low, high;  // [low, high)
    std::uint64_t count;
  };
  void add(double x);  // a non-finite return is not counted (count() says how many were)
  // From the first to the last non-empty bin; before kBuffered returns, kBins bins over the
  // range of those seen. Empty when nothing was counted.
  std::vector<Bin> bins() const;
  std::uint64_t count() const { return count_; }
  double min() const { return min_; }
  double max() const { return max_; }

private:
  void freeze();
  void place(double x);
  std::vector<double> buffer_;
  std::vector<std::uint64_t> counts_;  // kBins once frozen
  double origin_ = 0.0, width_ = 0.0;
  std::uint64_t count_ = 0;
  double min_ = 0.0, max_ = 0.0;
};

struct SimulationResult {
  double mean = 0.0, std_error = 0.0;  // of the discounted return over the horizon
  double ci_low = 0.0, ci_high = 0.0;  // 95% normal interval
  double truncation_bound = 0.0;       // gamma^H max|R| / (1 - gamma): the horizon's bias, in size
  // The exact objective minus the expected truncated return is the discounted tail
  // gamma^H E[V_tail], between these (gamma^H min R / (1 - gamma) and the same with max R).
  double bias_low = 0.0, bias_high = 0.0;
  std::uint64_t episodes = 0, horizon = 0;  // episodes: those completed
  // Properties (simulate_property): the fraction of episodes the horizon left undecided.
  double undecided = 0.0;
  bool interrupted = false;                 // the stop flag ended it early
  ReturnHistogram returns;                  // the completed episodes' returns
};

// The verdict of comparing an exact objective (certified to within `bound`) with a simulation.
enum class SimulationVerdict {
  agrees,        // inside the interval, and the horizon's bias is narrower than the interval
  inconclusive,  // inside only because the horizon's possible bias is wider than the interval
  disagrees,     // outside [ci_low + bias_low - bound, ci_high + bias_high + bound]
};
SimulationVerdict simulation_verdict(const SimulationResult& r, double exact, double bound);

// Rewards are the expected R(s,a) (fa-mdp/1 folds per-successor rewards into it).
SimulationResult simulate(const Model& model, const PeriodicPolicy& policy,
                          const SimulationOptions& options);

}  // namespace apsolve
