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

double max_abs_tables(const ValueTables& W) {
  double m = 0.0;
  for (const auto& t : W)
    for (double v : t) m = std::max(m, std::abs(v));
  return m;
}

Certificate certify(const PhaseOperators& ops, ValueTables& W, PhaseOperators::Workspace& ws) {
  Certificate c;
  c.values = W[0];
  ops.optimal_cycle(W, ws);
  for (std::size_t s = 0; s < c.values.size(); ++s)
    c.residual = std::max(c.residual, std::abs(W[0][s] - c.values[s]));
  // W_0 is the table before the cycle G* W_0.
  c.bound = certified_bound(ops.contraction_modulus(), c.residual, ops.rounding_allowance(max_abs_tables(W))).table_bound;
  return c;
}

}  // namespace apsolve
