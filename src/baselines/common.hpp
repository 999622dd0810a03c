// Shared by the baseline sources: budget checks and the exact evaluation that turns a
// produced policy into an honest objective.
#pragma once
#include <algorithm>
#include <string>

#include <fmt/format.h>

#include "apsolve/baselines.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/solvers.hpp"

namespace apsolve::baseline_detail {

// Refuses before allocating: names the method, the size and the bytes.
inline void check_budget(const std::string& method, const BaselineSize& size,
                         const BaselineOptions& o, const std::string& what = "states") {
  const std::uint64_t budget = o.limits.memory_bytes();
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

// The outcome of a method that ran `solver` and then `evaluation`: the first that did not
// converge names the status (an interruption of either wins); the bound is the evaluation's.
inline Outcome combined(const Outcome& solver, const Outcome& evaluation) {
  Outcome o = evaluation;
  if (evaluation.status != Status::interrupted && !solver.converged()) o.status = solver.status;
  o.iterations = solver.iterations;
  o.sweeps = add_sat(solver.sweeps, evaluation.sweeps);
  return o;
}

// Evaluates `policy` exactly in the persistent model and stores objective, values and the
// outcome of `solver` followed by this evaluation (seconds are the caller's).
// The evaluation gets what the solver left of --max-sweeps (at least one sweep: an objective
// is always reported, with the cap's status).
inline void evaluate_into(const Model& model, const BaselineOptions& o, const Outcome& solver,
                          BaselineResult& res) {
  Limits limits = o.limits;
  if (limits.max_sweeps) limits.max_sweeps = std::max<std::uint64_t>(1, *limits.max_sweeps - std::min(*limits.max_sweeps, solver.sweeps));
  const EvaluationResult ev = evaluate_policy(model, res.policy, {limits});
  res.objective = ev.objective;
  res.values = ev.values;
  res.outcome = combined(solver, ev.outcome);
}

}  // namespace apsolve::baseline_detail
