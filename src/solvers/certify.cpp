#include "solvers/certify.hpp"

#include <algorithm>
#include <cmath>

namespace apsolve {

double max_abs_tables(const ValueTables& W) {
  double m = 0.0;
  for (const auto& t : W)
    for (double v : t) m = std::max(m, std::abs(v));
  return m;
}

Certificate certify(const PhaseOperators& ops, ValueTables& W) {
  Certificate c;
  c.values = W[0];
  ops.optimal_cycle(W);
  for (std::size_t s = 0; s < c.values.size(); ++s)
    c.residual = std::max(c.residual, std::abs(W[0][s] - c.values[s]));
  const double gL = ops.contraction_modulus();
  c.bound = c.residual / (1.0 - gL) + ops.rounding_allowance(max_abs_tables(W));
  return c;
}

}  // namespace apsolve
