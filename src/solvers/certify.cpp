#include "solvers/certify.hpp"

#include <algorithm>
#include <cmath>

namespace apsolve {

CycleBound certified_bound(double gL, double residual, double rounding) {
  CycleBound b;
  const double tail = gL * residual / (1.0 - gL);
  b.bound = tail + rounding;
  b.table_bound = residual / (1.0 - gL) + rounding;
  b.precision_limit = tail <= rounding;
  return b;
}

double max_abs_table(std::span<const double> table) {
  double m = 0.0;
  for (double v : table) m = std::max(m, std::abs(v));
  return m;
}

double max_abs_tables(const ValueTables& W) { return max_abs_table(W.flat()); }

}  // namespace apsolve
