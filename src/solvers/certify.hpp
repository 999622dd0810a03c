// The certified bound shared by AP-PI and the final report of every solver: one optimality
// cycle G* from W_0 and the gamma^L contraction of Lemma 2.
#pragma once
#include <vector>

#include "apsolve/operators.hpp"

namespace apsolve {

struct Certificate {
  std::vector<double> values;  // W_0 before the cycle (the reported V)
  double residual = 0.0;       // max_s |(G* W)_0(s) - W_0(s)|
  double bound = 0.0;          // >= max_s |V(s) - V*(s)|
};

double max_abs_tables(const ValueTables& W);

// ||W_0 - W_0*|| <= ||G* W_0 - W_0|| / (1 - gamma^L) (+ rounding). Leaves G* W in W, a fine
// warm start for whatever comes next.
Certificate certify(const PhaseOperators& ops, ValueTables& W, PhaseOperators::Workspace& ws);

}  // namespace apsolve
