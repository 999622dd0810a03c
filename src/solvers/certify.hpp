// Helpers of the certified bound (certified_bound itself is declared in apsolve/operators.hpp):
// the certificate type that solvers/loops.hpp's certify() returns, and max |W| over tables.
#pragma once
#include <span>
#include <vector>

#include "apsolve/operators.hpp"

namespace apsolve {

struct Certificate {
  std::vector<double> values;  // W_0 before the cycle (the reported V), owned rows
  double residual = 0.0;       // max_s |(G* W)_0(s) - W_0(s)|
  double bound = 0.0;          // >= max_s |V(s) - V*(s)|
};

double max_abs_table(std::span<const double> table);
double max_abs_tables(const ValueTables& W);

}  // namespace apsolve
