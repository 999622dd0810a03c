// The one sparse backup kernel. Every solver — AP-PI evaluation (Eq. 5), improvement
// (Eq. 8), AP-VI (Eq. 11) and the baselines' standard solvers — calls backup_state.
//
//   q[a] = R(s,a) + gamma * sum_{s'} P(s'|s,a) * W[s' * next_stride + next_fixed[a]]
//
// W is the next phase's value table indexed by (state, fixed part of the previous action at
// the next phase): W_{t+1}[s', x] = Q_{t+1}(s', Gamma_{t+1,a}(pi_{t+1}(a, s'))) with x the
// fixed part of a (or the max over free factors for the optimality operator). For a
// standard MDP next_stride = 1 and next_fixed = nullptr.
#pragma once
#include <cstdint>

#include "apsolve/model.hpp"

namespace apsolve {

// One row r = (s,a); `w` already points at column x = fixed part of a at the next phase.
inline double backup_row(const TransitionMatrix& P, const double* reward, double gamma,
                         std::uint64_t r, const double* w, std::uint32_t next_stride) {
  const std::uint32_t* col = P.column().data();
  const double* val = P.value().data();
  double acc = 0.0;
  for (std::uint64_t j = P.row_start()[r], je = P.row_start()[r + 1]; j < je; ++j)
    acc += val[j] * w[std::uint64_t{col[j]} * next_stride];
  return reward[r] + gamma * acc;
}

// Fetches into cache the entries of w that backup_row(P, ..., r, w, next_stride) gathers: called
// for a row some states ahead of the sweep, it overlaps the gathers' DRAM latency.
[[gnu::always_inline]] inline void prefetch_gathers(const TransitionMatrix& P, std::uint64_t r, const double* w,
                                                    std::uint32_t next_stride) {
  const std::uint32_t* col = P.column().data();
  for (std::uint64_t j = P.row_start()[r], je = P.row_start()[r + 1]; j < je; ++j)
    __builtin_prefetch(w + std::uint64_t{col[j]} * next_stride);
}

// All rows of state s: q[a] for every action a of the group.
inline void backup_state(const TransitionMatrix& P, const double* reward, double gamma,
                         std::uint32_t s, const double* W, std::uint32_t next_stride,
                         const std::uint32_t* next_fixed, double* q) {
  const std::uint64_t r0 = P.group_start()[s], r1 = P.group_start()[s + 1];
  for (std::uint64_t r = r0; r < r1; ++r)
    q[r - r0] = backup_row(P, reward, gamma, r, W + (next_fixed ? next_fixed[r - r0] : 0u),
                           next_stride);
}

}  // namespace apsolve
