#include "solvers/certify.hpp"

#include <algorithm>
#include <cmath>

namespace apsolve {

CycleBound certified_bound(double gL, const ChangeRange& change, double rounding) {
  CycleBound b;
  if (change.empty()) {  // nothing was written: no state, nothing to bound beyond rounding
    b.bound = b.table_bound = rounding;
    b.precision_limit = true;
    return b;
  }
  // Halves first: high - low overflows when the change spans more than the largest double.
  double half_width = change.high / 2 - change.low / 2;
  b.centre = (change.low / 2 + change.high / 2) / (1.0 - gL);
  if (!std::isfinite(b.centre)) b.centre = 0.0, half_width = change.residual();  // uncentred: max |d|
  const double tail = gL * half_width / (1.0 - gL);
  b.bound = tail + rounding;
  b.table_bound = half_width / (1.0 - gL) + rounding;
  b.precision_limit = tail <= rounding;
  return b;
}

void centre_tables(ValueTables& W, double discount, double centre) {
  if (centre == 0.0) return;
  const std::size_t L = W.size();
  double shift = centre;  // gamma^(L-t) centre, from t = L-1 down to 0
  for (std::size_t t = L; t-- > 0;) {
    shift *= discount;
    if (shift == 0.0) break;  // gamma = 0 (or underflow): nothing moves
    for (double& w : W[t]) w += shift;
  }
}

// Four running maxima: one chain of dependent maxsd is latency-bound (every cycle's bound
// takes max |W_0|). The same value: max is exact in any order (a NaN is skipped either way).
double max_abs_table(std::span<const double> table) {
  double m[4] = {0.0, 0.0, 0.0, 0.0};
  const std::size_t n = table.size(), n4 = n - n % 4;
  for (std::size_t i = 0; i < n4; i += 4)
    for (std::size_t k = 0; k < 4; ++k) m[k] = std::max(m[k], std::abs(table[i + k]));
  for (std::size_t i = n4; i < n; ++i) m[0] = std::max(m[0], std::abs(table[i]));
  return std::max(std::max(m[0], m[1]), std::max(m[2], m[3]));
}

double max_abs_tables(const ValueTables& W) { return max_abs_table(W.flat()); }

}  // namespace apsolve
