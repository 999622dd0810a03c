// Model generators behind `apgen` (docs/generators.md): the paper's Figure-1
// counterexample, seeded random FA-MDPs and structured families that scale.
//
// Every generator validates its options (std::invalid_argument naming the option) and
// computes the exact size of the model it will build; there is one generator per family,
// `generate_X`, which emits the model state by state into a ModelSink (apsolve/model_sink.hpp)
// without holding it. `make_X` collects it into a Model after check_memory (ResourceError).
#pragma once
#include <cstdint>
#include <random>
#include <vector>

#include "apsolve/model.hpp"
#include "apsolve/model_sink.hpp"

namespace apsolve {

// Figure 1 of the paper, reconstructed from Section 3 (see docs/figure1.md).
Model make_figure1();
ModelSize figure1_size();
void generate_figure1(ModelSink& sink);

struct RandomOptions {
  std::uint32_t states = 10;
  std::vector<std::uint32_t> sizes{2, 2};        // values per factor
  std::vector<std::uint32_t> persistence{1, 2};  // c_k per factor
  std::uint32_t successors = 3;                  // per (s,a); 1 gives a deterministic model
  double reward_min = 0.0, reward_max = 1.0;
  double discount = 0.95;
  std::uint64_t seed = 1;
  bool uniform_initial = false;    // false: probability 1 on state 0
  std::uint64_t memory_limit = 0;  // 0: default_memory_limit()
};
ModelSize random_size(const RandomOptions& options);
Model make_random(const RandomOptions& options);
void generate_random(const RandomOptions& options, ModelSink& sink);  // no memory check: the sink's

// A portfolio of m = persistence.size() assets rebalanced at different frequencies
// (docs/generators.md, "portfolio"). State = (regime of each asset, drawdown bucket);
// factor k = allocation level of asset k, changeable every persistence[k] steps.
struct PortfolioOptions {
  std::vector<std::uint32_t> persistence{1, 4};  // e.g. stock weekly, real estate monthly
  std::uint32_t levels = 3;                      // allocation levels 0..levels-1 per asset
  std::uint32_t regimes = 3;                     // market regimes per asset (0 = worst)
  std::uint32_t drawdown = 4;  // drawdown buckets 0..drawdown-1 (0 = at the high-water mark)
  double regime_stay = 0.8;    // probability that no asset changes regime in a step
  double return_low = -1.0;    // mean return (% per step) in regime 0
  double return_high = 1.5;    // mean return (% per step) in the best regime
  std::vector<double> volatility{2.0};  // % per step, one per asset or one for all
  double risk_aversion = 0.05;          // penalty per unit of portfolio variance (%^2)
  double drawdown_penalty = 0.25;       // penalty per drawdown bucket per step
  double move_rate = 0.5;  // probability of a drawdown move at full volatility exposure
  double tilt = 0.8;       // how strongly the mean return tilts the move direction
  double discount = 0.95;
  std::uint64_t memory_limit = 0;  // 0: default_memory_limit()
};
ModelSize portfolio_size(const PortfolioOptions& options);
Model make_portfolio(const PortfolioOptions& options);
void generate_portfolio(const PortfolioOptions& options, ModelSink& sink);  // no memory check: the sink's

// A rows x cols grid of signalised junctions whose controllers switch at different rates
// (docs/generators.md, "traffic"). State = queue length of each approach (north-south and
// east-west per junction); factor k = green direction of junction k (row-major).
struct TrafficOptions {
  std::uint32_t rows = 2, cols = 2;
  std::vector<std::uint32_t> persistence{2, 3, 3, 2};  // per junction (one value: all)
  std::uint32_t capacity = 2;                          // queue levels 0..capacity per approach
  double arrival = 0.03;  // per-step probability of an outside arrival, per queue
  double service = 0.15;  // per-step probability that a green queue discharges a car
  double discount = 0.95;
  std::uint64_t memory_limit = 0;  // 0: default_memory_limit()
};
ModelSize traffic_size(const TrafficOptions& options);
Model make_traffic(const TrafficOptions& options);
void generate_traffic(const TrafficOptions& options, ModelSink& sink);  // no memory check: the sink's

// Portable uniform draws from std::mt19937_64, whose output sequence the standard fixes
// (the std::uniform_*_distribution algorithms are implementation-defined).
double uniform_unit(std::mt19937_64& rng);                           // [0, 1), 53 random bits
std::uint64_t uniform_below(std::mt19937_64& rng, std::uint64_t n);  // [0, n), unbiased, n > 0

}  // namespace apsolve
