// Action elimination in AP-PI's improvement (MacQueen's test; Puterman, MDPs, Sec. 6.7):
// the enclosure of W* that one improvement pass gives, and the commit of what it proves.
// The proof is in docs/algorithms.md, "Action elimination".
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "apsolve/model_checks.hpp"
#include "apsolve/operators.hpp"
#include "solvers/elimination.hpp"

namespace apsolve {

void PhaseOperators::enable_elimination(Workspace& ws) const {
  Elimination& el = ws.elimination;
  el.bytes_per_state = (model_->num_actions() + 7) / 8;
  el.threshold = std::numeric_limits<double>::infinity();
  const std::uint64_t n = std::uint64_t{el.bytes_per_state} * model_->num_states();
  el.eliminated.assign(period(), std::vector<std::uint8_t>(n, 0));
  el.pending.assign(period(), std::vector<std::uint8_t>(std::uint64_t{model_->num_actions()} * model_->num_states(), 0));
  el.chosen.assign(period(), std::vector<std::uint8_t>(n, 0));
  el.fresh.assign(std::uint64_t{model_->num_actions()} * model_->num_states(), 0);
  el.last_tie.assign(period(), std::numeric_limits<double>::quiet_NaN());
  el.any_eliminated = false;
  el.previous = layout_.zero_tables();
}

// Q_t(s, a) = r + gamma P_a W_u moves by gamma P_a D, D = W_u - previous in [moved.low,
// moved.high] (rows sum to 1 within eta), for the candidate and for the incumbent alike; the
// incumbent was within last_tie of the last pass's best. Rounding: two rows in each pass.
double PhaseOperators::skip_allowance(const ChangeRange& moved, double last_tie, double rounding) const {
  if (moved.empty() || !std::isfinite(last_tie)) return std::numeric_limits<double>::infinity();
  const double g = model_->discount, eta = kProbabilitySumTolerance;
  return g * (moved.high - moved.low) + g * eta * (std::abs(moved.high) + std::abs(moved.low)) + last_tie + 4.0 * rounding;
}

ChangeRange PhaseOperators::advance_previous(std::uint32_t u, const ValueTables& W, Workspace& ws, double& scale) const {
  const double* now = W[u].data();
  ValueTables& P = ws.elimination.previous;
  if (P.size() != W.size() || P[u].size() != W[u].size())
    throw std::invalid_argument("the elimination workspace was not made for these tables");
  double* prev = P[u].data();
  const std::int64_t n = std::int64_t(W[u].size());
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, big = 0.0;
#pragma omp parallel for if (threads_ > 1 && n >= (1 << 20)) num_threads(threads_) schedule(static) \
    reduction(min : lo) reduction(max : hi, big)
  for (std::int64_t i = 0; i < n; ++i) {
    const double d = now[i] - prev[i];
    lo = std::min(lo, d), hi = std::max(hi, d);
    big = std::max({big, std::abs(now[i]), std::abs(prev[i])});
    prev[i] = now[i];
  }
  scale = big;
  return ChangeRange{lo, hi};
}

// W* - W lies in [lo, hi] with hi = max(delta)+ / (1 - g) and lo = max(min(delta)- / (1 - g),
// -table_bound), g = gamma (1 + eta) (rows sum to 1 within eta); so Q*_t(s, a) - Q_t(s, a) lies in
// [g lo, g hi], and a candidate more than g (hi - lo) (+ rounding) below the best is never optimal.
double PhaseOperators::elimination_threshold(const ChangeRange& delta, double table_bound, double rounding) const {
  const double g = model_->discount * (1.0 + kProbabilitySumTolerance);
  if (delta.empty() || !(g < 1.0) || !std::isfinite(table_bound)) return std::numeric_limits<double>::infinity();
  const double hi = std::max(delta.high, 0.0) / (1.0 - g) + rounding;
  const double lo = std::max(std::min(delta.low, 0.0) / (1.0 - g), -table_bound) - rounding;
  return g * (hi - lo) + 2.0 * rounding;
}

bool PhaseOperators::settle_elimination(Workspace& ws, double threshold) const {
  Elimination& el = ws.elimination;
  el.threshold = threshold;
  if (!el.enabled() || !std::isfinite(threshold)) return el.any_eliminated;
  // The gaps this pass recorded prove what lies above this pass's own threshold.
  int first = 1;
  while (first < 256 && !(gap_floor(std::uint8_t(first)) > threshold)) ++first;
  if (first == 256) return el.any_eliminated;
  const std::uint32_t A = model_->num_actions(), B = el.bytes_per_state;
  const std::int64_t S = model_->num_states();
  bool any = false;
  for (std::uint32_t t = 0; t < period(); ++t) {
    std::uint8_t* e = el.eliminated[t].data();
    const std::uint8_t* g = el.pending[t].data();
#pragma omp parallel for if (threads_ > 1 && S * A >= (1 << 20)) num_threads(threads_) schedule(static) reduction(|| : any)
    for (std::int64_t s = 0; s < S; ++s)
      for (std::uint32_t a = 0; a < A; ++a)
        if (g[std::uint64_t(s) * A + a] >= first) e[std::uint64_t(s) * B + a / 8] |= std::uint8_t(1u << (a % 8)), any = true;
  }
  return el.any_eliminated = el.any_eliminated || any;
}

}  // namespace apsolve
