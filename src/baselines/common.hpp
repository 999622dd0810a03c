// Shared by the baseline sources: budget checks and the exact evaluation that turns a
// produced policy into an honest objective.
#pragma once
#include <string>

#include <fmt/format.h>

#include "apsolve/baselines.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/solvers.hpp"

namespace apsolve::baseline_detail {

inline std::uint64_t budget_of(const BaselineOptions& o) {
  return o.budget ? o.budget : default_memory_limit();
}

// Refuses before allocating: names the method, the size and the bytes.
inline void check_budget(const std::string& method, const BaselineSize& size,
                         const BaselineOptions& o, const std::string& what = "states") {
  const std::uint64_t budget = budget_of(o);
  if (size.bytes > budget)
    throw ResourceError(fmt::format(
        "{}: the problem would have {} {}, {} (state, action) rows and up to {} transition "
        "entries, needing about {}; the budget is {} (raise it with --budget)",
        method, size.states, what, size.actions, size.entries, format_bytes(size.bytes),
        format_bytes(budget)));
}

inline std::uint64_t mdp_bytes(std::uint64_t states, std::uint64_t rows, std::uint64_t entries) {
  // CSR (group and row offsets, columns, values), rewards, values and choices.
  return add_sat(add_sat(mul_sat(states, 8 + 8 + 4), mul_sat(rows, 8 + 8)), mul_sat(entries, 4 + 8));
}

// Evaluates `policy` exactly in the persistent model and stores objective, values, bound.
inline void evaluate_into(const Model& model, const BaselineOptions& o, BaselineResult& res) {
  SolveOptions so;
  so.tolerance = o.tolerance;
  so.stop = o.stop;
  so.memory_limit = o.budget;
  so.threads = o.threads;
  const EvaluationResult ev = evaluate_policy(model, res.policy, so);
  res.objective = ev.objective;
  res.values = ev.values;
  res.error_bound = ev.error_bound;
  res.converged = res.converged && ev.converged;
}

}  // namespace apsolve::baseline_detail
