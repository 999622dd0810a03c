// The one reduction of the improvement and optimality steps (Eq. 8, Eq. 11) over the candidate
// actions of one (state, fixed part): the free parts of phase t for AP-PI and AP-VI, or every
// row of a state's group for the baselines' standard PI. Two backends: the value (the max of Q)
// and the choice under the one tie rule. Header-only so the hot loops inline it.
#pragma once
#include <algorithm>
#include <cstdint>
#include <limits>

namespace apsolve {

// Candidates base + offset[f], f < count: the free parts of a phase for one fixed part (Eq. 4).
struct FreeParts {
  const std::uint32_t* offset;
  std::uint32_t count;
  std::uint32_t base;
  std::uint32_t operator[](std::uint32_t f) const { return base + offset[f]; }
};

// Candidates 0, ..., count - 1: every action (row) of a state in a standard MDP.
struct AllRows {
  std::uint32_t count;
  std::uint32_t operator[](std::uint32_t f) const { return f; }
};

inline constexpr std::uint32_t kNoIncumbent = std::numeric_limits<std::uint32_t>::max();

// Value backend: max over the candidates c of q[c[f]].
template <class Candidates>
double best_value(const double* q, const Candidates& c) {
  double best = -std::numeric_limits<double>::infinity();
  for (std::uint32_t f = 0; f < c.count; ++f) best = std::max(best, q[c[f]]);
  return best;
}

// Choice backend, the one tie rule (docs/algorithms.md, "Improvement"): the incumbent action
// stays unless `best` (best_value of the same candidates) beats it by more than `tie`;
// otherwise, or without an incumbent (kNoIncumbent), the lowest-index candidate within `tie`
// of the max wins. Keeping the incumbent is what stops policy iteration cycling between ties.
template <class Candidates>
std::uint32_t choose(const double* q, const Candidates& c, double best, std::uint32_t incumbent,
                     double tie) {
  if (incumbent != kNoIncumbent && q[incumbent] >= best - tie) return incumbent;
  std::uint32_t f = 0;
  while (f + 1 < c.count && q[c[f]] < best - tie) ++f;
  return c[f];
}

}  // namespace apsolve
