// AP-PI, Algorithm 1: evaluate the L-periodic policy (warm-started), improve every phase by
// Eq. 8, stop when no phase changes and the certified bound meets the tolerance.
#include <chrono>
#include <cmath>
#include <random>

#include "apsolve/limits.hpp"
#include "apsolve/solvers.hpp"
#include "solvers/certify.hpp"

namespace apsolve {

namespace {

constexpr double kGainFraction = 0.01;

}  // namespace

SolveResult solve_ap_pi(const Model& model, const SolveOptions& options) {
  const std::uint64_t limit = options.memory_limit ? options.memory_limit : default_memory_limit();
  check_memory("AP-PI's value and policy tables", solver_bytes(model, options), limit);
  const PhaseOperators ops(model, options.threads);
  return solve_ap_pi(ops, options);
}

SolveResult solve_ap_pi(const PhaseOperators& ops, const SolveOptions& options) {
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  auto since = [](clock::time_point t0) { return std::chrono::duration<double>(clock::now() - t0).count(); };
  const std::uint64_t limit = options.memory_limit ? options.memory_limit : default_memory_limit();
  const Model& model = ops.model();
  const std::uint32_t L = model.period(), S = model.num_states();
  SolveResult res;
  res.method = "ap-pi";
  res.policy = options.initial_policy_seed ? ops.random_policy(*options.initial_policy_seed)
                                           : ops.initial_policy();
  ValueTables W = ops.zero_tables();
  PhaseOperators::Workspace ws = ops.workspace();
  Certificate cert;
  bool certified = false;
  // Inexact evaluation (as in modified/inexact PI): while the policy still changes a lot,
  // evaluating it to full precision is wasted work, so the target follows the last
  // improvement's gain; `floor_tol` is the target once the policy is stable, and it shrinks
  // only when a stable policy fails to certify.
  double floor_tol = options.tolerance / 4, gain = INFINITY;
  res.status = Status::iteration_limit;
  res.caps = solve_caps(model, options);
  res.evaluation = options.evaluation == Evaluation::automatic
                       ? choose_evaluation(model, limit)
                       : EvaluationChoice{options.evaluation, "requested"};

  while (res.iterations < res.caps.iterations) {
    if (options.stop && options.stop->load()) { res.status = Status::interrupted; break; }
    const auto t_eval = clock::now();
    const double eval_tol = std::max(floor_tol, kGainFraction * gain);
    const EvaluationStep ev = evaluate_in_place(ops, res.policy, W, res.evaluation.method, eval_tol,
                                                res.caps.sweeps - res.sweeps, options.stop, limit, ws);
    res.evaluation_seconds += since(t_eval);
    res.sweeps += ev.sweeps;
    const bool at_floor = ev.status == Status::precision_limit;
    if (ev.status != Status::converged && !at_floor) { res.status = ev.status; break; }
    ++res.iterations;

    // Ties within the evaluation error are not improvements: that keeps PI from cycling once
    // the evaluation is precise; loose early evaluations only use the user's tie tolerance.
    const bool precise = eval_tol <= floor_tol;
    const double tie = std::max(options.tie_tolerance * std::max(1.0, max_abs_tables(W)),
                                precise ? 2.0 * ev.table_bound : 0.0);
    const auto t_imp = clock::now();
    std::uint64_t changed = 0;
    gain = 0.0;
    for (std::uint32_t t = 0; t < L; ++t) {
      const SweepStats st = ops.improve_phase(t, W, res.policy, tie, true, ws);
      changed += st.changed;
      gain = std::max(gain, st.max_gain);
    }
    res.improvement_seconds += since(t_imp);

    certified = false;
    double bound = INFINITY;
    if (changed == 0 && precise) {
      cert = certify(ops, W, ws);
      certified = true;
      bound = cert.bound;
    }
    res.history.push_back({res.iterations, res.sweeps, changed, ev.residual, bound, since(start)});
    if (options.progress)
      options.progress({"ap-pi", res.iterations, res.sweeps, ev.residual, bound, since(start), changed});
    if (changed == 0) {
      if (!precise) { gain = 0.0; continue; }  // stable under a loose evaluation: tighten first
      if (cert.bound <= options.tolerance) { res.status = Status::converged; break; }
      if (at_floor) { res.status = Status::precision_limit; break; }
      floor_tol = std::max(floor_tol / 16, ops.rounding_allowance(max_abs_tables(W)));
      gain = 0.0;
    }
  }
  if (!certified) cert = certify(ops, W, ws);  // the bound is reported however the loop ended
  res.converged = res.status == Status::converged;
  res.values = std::move(cert.values);
  res.error_bound = cert.bound;
  for (std::uint32_t s = 0; s < S; ++s) res.objective += model.initial[s] * res.values[s];
  res.seconds = since(start);
  return res;
}

}  // namespace apsolve
