// Model generators behind `apgen` (docs/generators.md): the paper's Figure-1
// counterexample, seeded random FA-MDPs and structured families that scale.
#pragma once
#include <cstdint>
#include <vector>

#include "apsolve/model.hpp"

namespace apsolve {

// Figure 1 of the paper, reconstructed from Section 3 (see docs/figure1.md).
Model make_figure1();

struct RandomOptions {
  std::uint32_t states = 10;
  std::vector<std::uint32_t> sizes{2, 2};        // values per factor
  std::vector<std::uint32_t> persistence{1, 2};  // c_k per factor
  std::uint32_t successors = 3;                  // per (s,a); 1 gives a deterministic model
  double reward_min = 0.0, reward_max = 1.0;
  double discount = 0.95;
  std::uint64_t seed = 1;
};
Model make_random(const RandomOptions& options);

}  // namespace apsolve
