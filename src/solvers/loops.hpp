// The solver loops, written once for every engine: the evaluation sweeps (Corollary 1), the
// certificate (Lemma 2), AP-PI (Algorithm 1) and AP-VI (Eq. 11-12). An engine (the concept
// `Engine` below says what it supplies) provides the cycles over its tables and the reductions
// that make every decision on global numbers, so that all ranks of a distributed engine run the
// same iterations and sweeps. SerialEngine (solvers/serial_engine.hpp) and the MPI engine
// (src/mpi/distributed_solvers.cpp) are the two.
#pragma once
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <functional>
#include <span>

#include "apsolve/operators.hpp"
#include "apsolve/solvers.hpp"
#include "solvers/certify.hpp"

namespace apsolve::loops {

// What the loops need of an engine; the reductions are identities serially:
//   local()                   layout, tables and policies of this engine
//   owned_states()            rows of W_0 this engine reports
//   max, sum, any             reductions over all engines
//   max_abs(v), max_abs(W)    over owned rows
//   rounding_allowance(scale) for the whole model
//   evaluation_cycle(pi, W), optimal_cycle(W)   W_0 new - old over all rows
//   select_rows(pi, cycles)   may copy pi's rows for the `cycles` more cycles predicted of pi
//   improve_phase(t, W, pi, tie, keep_incumbent)   stats over all rows
//   improve_optimal_phase(t, W, pi, tie)   the same, writing W_t <- the max (stats over all rows)
//   settle_elimination(threshold)   commits what an improvement pass proved (PhaseOperators');
//                             whether any candidate is eliminated, on any engine
//   reports()                 this engine calls options.progress
//   kFinishInterrupted        certify and finish after an interruption
template <class E>
concept Engine = requires(E& e, const E& c, const PeriodicPolicy& pi, PeriodicPolicy& policy, ValueTables& W,
                          const ValueTables& cW, std::span<const double> v, double x, std::uint64_t n, bool b,
                          std::uint32_t t) {
  { c.local() } -> std::same_as<const PhaseOperators&>;
  { c.owned_states() } -> std::convertible_to<std::uint32_t>;
  { c.max(x) } -> std::convertible_to<double>;
  { c.sum(n) } -> std::convertible_to<std::uint64_t>;
  { c.any(b) } -> std::convertible_to<bool>;
  { c.max_abs(v) } -> std::convertible_to<double>;
  { c.max_abs(cW) } -> std::convertible_to<double>;
  { c.rounding_allowance(x) } -> std::convertible_to<double>;
  { e.evaluation_cycle(pi, W) } -> std::same_as<ChangeRange>;
  { e.optimal_cycle(W) } -> std::same_as<ChangeRange>;
  e.select_rows(pi, x);
  { e.improve_phase(t, W, policy, x, b) } -> std::same_as<SweepStats>;
  { e.improve_optimal_phase(t, W, policy, x) } -> std::same_as<SweepStats>;
  { e.settle_elimination(x) } -> std::convertible_to<bool>;
  { c.reports() } -> std::convertible_to<bool>;
  { E::kFinishInterrupted } -> std::convertible_to<bool>;
};

using clock = std::chrono::steady_clock;
inline double since(clock::time_point t0) { return std::chrono::duration<double>(clock::now() - t0).count(); }

template <Engine E>
bool stopped(const E& e, const std::atomic<bool>* stop) {
  return e.any(stop && stop->load(std::memory_order_relaxed));
}

// Evaluation sweeps from W until the certified bound is at most `tolerance`, until `budget`
// cycles in all (`done` of them before this call); stops at the precision limit, where more
// sweeps cannot certify anything tighter, and (status sweep_limit) when observe(step), which
// sees every cycle, returns false.
template <Engine E, class Observe>
EvaluationStep sweep(E& e, const PeriodicPolicy& pi, ValueTables& W, double tolerance, std::uint64_t budget,
                     std::uint64_t done, const std::atomic<bool>* stop, Observe&& observe) {
  const double gL = e.local().contraction_modulus();
  EvaluationStep step{Status::sweep_limit, INFINITY, INFINITY, INFINITY, done};
  double last_width = 0.0;
  while (step.sweeps < budget) {
    if (stopped(e, stop)) return step.status = Status::interrupted, step;
    // Copying the policy's rows costs about a cycle (several into fresh memory): the engine
    // decides from the cycles still to run, predicted once two cycles have measured the
    // contraction of the bound (the span contracts by at most gamma^L per cycle).
    if (step.sweeps >= done + 2) {
      const double c = std::min(step.contraction, gL);
      const double left = double(budget - step.sweeps);
      const double needed = c > 0.0 ? std::ceil(std::log(tolerance / step.bound) / std::log(c)) : 1.0;
      const auto t0 = clock::now();
      e.select_rows(pi, std::clamp(needed, 1.0, left));
      step.selection_seconds += since(t0);
    }
    const ChangeRange change = e.evaluation_cycle(pi, W);
    ++step.sweeps;
    step.residual = change.residual();
    const CycleBound b = certified_bound(gL, change, e.rounding_allowance(e.max_abs(W[0])));
    centre_tables(W, e.local().model().discount, b.centre);
    const double width = change.empty() ? 0.0 : change.high - change.low;
    step.contraction = step.sweeps > done + 1 && last_width > 0.0 ? width / last_width : 1.0;
    last_width = width;
    step.bound = b.bound;
    step.table_bound = b.table_bound;
    const bool more = observe(step);
    if (step.bound <= tolerance) return step.status = Status::converged, step;
    if (b.precision_limit) return step.status = Status::precision_limit, step;
    if (!more) break;
  }
  return step;
}

// One evaluation as `choice` says (solvers.hpp): `solve(pi, W, tolerance)` is the engine's
// linear solve (direct or Krylov), then sweeps certify. Under a provisional Krylov choice
// (probe) the sweeps run first and hand over to the solve once, from the kProbeCycles-th cycle
// on, the contraction they measure (geometric mean of the last two cycles') needs more cycles
// to reach the tolerance than a Krylov solve costs. `on_cycle` sees every cycle, numbered
// from the evaluation's first.
template <Engine E, class LinearSolve>
EvaluationStep evaluate(E& e, const EvaluationChoice& choice, const PeriodicPolicy& pi, ValueTables& W,
                        double tolerance, std::uint64_t budget, const std::atomic<bool>* stop,
                        LinearSolve&& solve, const std::function<void(const EvaluationStep&)>& on_cycle = {}) {
  const auto report = [&](const EvaluationStep& s) {
    if (on_cycle && e.reports()) on_cycle(s);
  };
  EvaluationStep probe{Status::sweep_limit, INFINITY, INFINITY, INFINITY, 0};
  if (choice.method != Evaluation::sweeps && choice.probe) {
    double previous = 1.0;
    probe = sweep(e, pi, W, tolerance, budget, 0, stop, [&](const EvaluationStep& s) {
      report(s);
      const double c = std::sqrt(s.contraction * previous);
      previous = s.contraction;
      if (s.sweeps < kProbeCycles) return true;
      const double needed = c < 1.0 ? std::log(tolerance / s.bound) / std::log(std::max(c, 1e-300)) : INFINITY;
      return needed <= choice.krylov_passes;
    });
    if (probe.status != Status::sweep_limit || probe.sweeps >= budget) return probe;
  }
  if (choice.method != Evaluation::sweeps) solve(pi, W, tolerance);
  // The certifying sweeps go on counting from the probe's.
  EvaluationStep last = sweep(e, pi, W, tolerance, budget, probe.sweeps, stop, [&](const EvaluationStep& s) {
    report(s);
    return true;
  });
  last.selection_seconds += probe.selection_seconds;
  return last;
}

// W_0* - W_0 lies in [low, high] / (1 - gamma^L) for d = G* W_0 - W_0 in [low, high] (+ rounding):
// the certificate of an optimality cycle just run on W (optimal_cycle, or AP-PI's fused
// improvement pass): `values` the owned rows of W_0 before it, `change` its d. Returns them
// centred, within the half-width; leaves G* W, centred, in W.
template <Engine E>
Certificate cycle_certificate(E& e, std::vector<double> values, const ChangeRange& change, ValueTables& W) {
  Certificate c;
  c.values = std::move(values);
  c.residual = change.residual();
  const CycleBound b = certified_bound(e.local().contraction_modulus(), change, e.rounding_allowance(e.max_abs(W)));
  c.bound = b.table_bound;
  for (double& v : c.values) v += b.centre;
  centre_tables(W, e.local().model().discount, b.centre);
  return c;
}

// The certificate by a cycle of its own (Lemma 2).
template <Engine E>
Certificate certify(E& e, ValueTables& W) {
  std::vector<double> values(W[0].begin(), W[0].begin() + e.owned_states());
  const ChangeRange change = e.optimal_cycle(W);
  return cycle_certificate(e, std::move(values), change, W);
}

// AP-PI's improvement pass fused with an optimality cycle (docs/algorithms.md, "The improvement
// pass"): phases t = L-1, ..., 0, each choosing pi_t for the Q_t it reads (the one tie rule,
// incumbent kept within `tie`) and writing W_t <- max_free Q_t, so that W becomes G* W.
struct ImprovementPass {
  std::uint64_t changed = 0;  // policy entries changed
  double gain = 0.0;          // max over entries of best - incumbent
  ChangeRange change;         // phase 0's: G* W_0 - W_0, the cycle's change
};
template <Engine E>
ImprovementPass improvement_pass(E& e, PeriodicPolicy& pi, ValueTables& W, double tie) {
  ImprovementPass p;
  for (std::uint32_t t = e.local().period(); t-- > 0;) {
    const SweepStats st = e.improve_optimal_phase(t, W, pi, tie);
    p.changed += st.changed;
    p.gain = std::max(p.gain, st.max_gain);
    p.change = st.change;
  }
  return p;
}

constexpr double kGainFraction = 0.01;

// AP-PI from pi and W (res.caps and res.evaluation set by the caller); evaluate(pi, W, target,
// sweep budget) is the engine's evaluation (its linear-solve hook, then sweep()). Returns the
// certificate of the final tables; values are the owned rows, pi the local policy.
template <Engine E, class Evaluate>
Certificate ap_pi(E& e, const SolveOptions& options, PeriodicPolicy& pi, ValueTables& W,
                  SolveResult& res, clock::time_point start, Evaluate&& evaluate) {
  Certificate cert;
  bool certified = false, pruned = false;  // pruned: some candidate is eliminated
  // Inexact evaluation (as in modified/inexact PI): while the policy still changes a lot,
  // evaluating it to full precision is wasted work, so the target follows the last
  // improvement's gain; `floor_tol` is the target once the policy is stable, and it shrinks
  // only when a stable policy fails to certify.
  double floor_tol = options.limits.tolerance / 4, gain = INFINITY;
  res.outcome.status = Status::iteration_limit;
  while (res.outcome.iterations < res.caps.iterations) {
    if (stopped(e, options.limits.stop)) { res.outcome.status = Status::interrupted; break; }
    const auto t_eval = clock::now();
    const double eval_tol = std::max(floor_tol, kGainFraction * gain);
    const EvaluationStep ev = evaluate(pi, W, eval_tol, res.caps.sweeps - res.outcome.sweeps);
    IterationRecord record{};
    record.evaluation_seconds = since(t_eval), record.selection_seconds = ev.selection_seconds;
    res.evaluation_seconds += record.evaluation_seconds;
    res.outcome.sweeps += ev.sweeps;
    const bool at_floor = ev.status == Status::precision_limit;
    if (ev.status != Status::converged && !at_floor) { res.outcome.status = ev.status; break; }
    ++res.outcome.iterations;

    // Ties within the evaluation error are not improvements: that keeps PI from cycling once
    // the evaluation is precise; loose early evaluations only use the user's tie tolerance.
    const bool precise = eval_tol <= floor_tol;
    const double scale = e.max_abs(W);
    const double tie = std::max(options.tie_tolerance * std::max(1.0, scale), precise ? 2.0 * ev.table_bound : 0.0);
    const auto t_imp = clock::now();
    // The pass is an optimality cycle too: where it may certify, W_0's rows before it are the
    // certificate's values (as certify keeps them).
    std::vector<double> before;
    if (precise) before.assign(W[0].begin(), W[0].begin() + e.owned_states());
    const ImprovementPass pass = improvement_pass(e, pi, W, tie);
    const std::uint64_t changed = pass.changed;
    gain = pass.gain;
    // Action elimination (docs/algorithms.md): what this pass marked is committed if its own
    // enclosure proves it (the tables it read: W_0 and the pass's W_1 .. W_{L-1}; phase 0's
    // change is the whole of its stacked change). A pass after a commit skips eliminated rows,
    // so its maxima are not G*'s: the certificate then takes a cycle of its own.
    const bool pruned_before = pruned;
    if (options.elimination)
      pruned = e.settle_elimination(e.local().elimination_threshold(
          pass.change, ev.table_bound, e.rounding_allowance(std::max(scale, e.max_abs(W)))));
    record.improvement_seconds = since(t_imp);
    res.improvement_seconds += record.improvement_seconds;

    // Otherwise the next evaluation starts from G* W: one Bellman sweep done (modified PI).
    certified = false;
    double bound = INFINITY;
    if (changed == 0 && precise) {
      const auto t_cert = clock::now();
      cert = pruned_before ? certify(e, W) : cycle_certificate(e, std::move(before), pass.change, W);
      record.certificate_seconds = since(t_cert);
      certified = true;
      bound = cert.bound;
    }
    record.iteration = res.outcome.iterations, record.sweeps = res.outcome.sweeps, record.changed = changed;
    record.residual = ev.residual, record.bound = bound, record.seconds = since(start);
    res.history.push_back(record);
    if (options.limits.progress && e.reports())
      options.limits.progress({"ap-pi", res.outcome.iterations, res.outcome.sweeps, ev.residual, bound, since(start), changed});
    if (changed == 0) {
      if (!precise) { gain = 0.0; continue; }  // stable under a loose evaluation: tighten first
      if (cert.bound <= options.limits.tolerance) { res.outcome.status = Status::converged; break; }
      if (at_floor) { res.outcome.status = Status::precision_limit; break; }
      floor_tol = std::max(floor_tol / 16, e.rounding_allowance(e.max_abs(W)));
      gain = 0.0;
    }
  }
  if (res.outcome.status == Status::interrupted && !E::kFinishInterrupted) return cert;
  if (!certified) cert = certify(e, W);  // the bound is reported however the loop ended
  res.outcome.error_bound = cert.bound;
  return cert;
}

// AP-VI from W = 0 (res.caps set by the caller): cycles of H*_0 until the bound meets the
// tolerance, then the greedy policy (Eq. 8, lowest index on ties) into pi. Returns the owned
// rows of the final W_0.
template <Engine E>
std::vector<double> ap_vi(E& e, const SolveOptions& options, PeriodicPolicy& pi, ValueTables& W,
                          SolveResult& res, clock::time_point start) {
  const std::uint32_t L = e.local().period();
  const double gL = e.local().contraction_modulus();
  res.outcome.status = Status::iteration_limit;
  double bound = INFINITY;
  while (res.outcome.iterations < res.caps.iterations && res.outcome.sweeps < res.caps.sweeps) {
    if (stopped(e, options.limits.stop)) { res.outcome.status = Status::interrupted; break; }
    const ChangeRange change = e.optimal_cycle(W);
    ++res.outcome.iterations, ++res.outcome.sweeps;
    const double residual = change.residual();
    const CycleBound cb = certified_bound(gL, change, e.rounding_allowance(e.max_abs(W)));
    centre_tables(W, e.local().model().discount, cb.centre);
    bound = cb.bound;
    res.history.push_back({res.outcome.iterations, res.outcome.sweeps, 0, residual, bound, since(start)});
    if (options.limits.progress && e.reports())
      options.limits.progress({"ap-vi", res.outcome.iterations, res.outcome.sweeps, residual, bound, since(start), 0});
    if (bound <= options.limits.tolerance) { res.outcome.status = Status::converged; break; }
    if (cb.precision_limit) { res.outcome.status = Status::precision_limit; break; }
  }
  if (res.outcome.status == Status::interrupted && !E::kFinishInterrupted) return {};
  if (res.outcome.status == Status::iteration_limit && res.outcome.sweeps >= res.caps.sweeps &&
      res.outcome.iterations < res.caps.iterations)
    res.outcome.status = Status::sweep_limit;
  res.evaluation_seconds = since(start);
  const auto t_imp = clock::now();
  pi = e.local().layout().initial_policy();  // every entry is overwritten (no incumbent)
  for (std::uint32_t t = 0; t < L; ++t) e.improve_phase(t, W, pi, 0.0, false);
  res.improvement_seconds = since(t_imp);
  std::vector<double> values(W[0].begin(), W[0].begin() + e.owned_states());
  res.outcome.error_bound = res.outcome.iterations == 0 ? certify(e, W).bound : bound;
  return values;
}

}  // namespace apsolve::loops
