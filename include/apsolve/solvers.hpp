// AP-PI (Algorithm 1), AP-VI (Eq. 11-12) and the evaluation of an L-periodic policy.
// Each call takes a typed options struct and returns a result value; nothing is global.
#pragma once
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "apsolve/limits.hpp"
#include "apsolve/model.hpp"
#include "apsolve/operators.hpp"
#include "apsolve/policy.hpp"

namespace apsolve {

// How AP-PI evaluates a policy (docs/algorithms.md):
//   sweeps: cyclic one-step backups T_{L-1}, ..., T_0 (Corollary 1), warm-started;
//   direct: the L-cyclic linear system (I - gamma M) W = R by UMFPACK;
//   krylov: the same system by Eigen's BiCGSTAB;
//   automatic: sweeps or krylov, chosen from the model by choose_evaluation.
// Every method ends with one certifying cycle, so all report the same kind of bound.
enum class Evaluation { automatic, sweeps, direct, krylov };
const char* to_string(Evaluation e);
std::optional<Evaluation> parse_evaluation(const std::string& name);  // "auto", "sweeps", ...

// What `automatic` becomes for this model (docs/algorithms.md, "Choosing the evaluation"):
// Krylov when a sweep contracts so little (gamma^L near 1) that the sweeps one evaluation needs
// cost more than a Krylov solve (which grows with L, shorter rows and a system out of cache),
// and its linear system fits the memory limit; sweeps otherwise.
// Direct is never chosen: it fills in. `reason` says why, for the summary line.
// The rule sees only gamma^L, but the sweeps' bound (the span of the change, certified_bound)
// contracts with the chain's mixing too, so a Krylov choice is provisional (`probe`): each
// evaluation first runs kProbeCycles sweeps and keeps sweeping when their measured
// contraction reaches the target within `krylov_passes` more cycles.
struct EvaluationChoice {
  Evaluation method = Evaluation::sweeps;
  std::string reason;
  bool probe = false;          // krylov chosen by the rule: sweeps first, Krylov if they are slow
  double krylov_passes = 0.0;  // the rule's cost of one Krylov solve, in sweep cycles
};
inline constexpr std::uint64_t kProbeCycles = 3;
EvaluationChoice choose_evaluation(const Model& model, std::uint64_t memory_limit = 0);
// The cost rule alone, from the model's figures (unknowns = sum_t |S| X_t; 0 leaves out the
// working-set term): for engines whose Krylov evaluation is matrix-free (no system to fit in
// memory) or that hold only part of the model.
EvaluationChoice choose_evaluation(double discount, std::uint32_t period, double mean_row_length,
                                   double unknowns = 0);
// Bytes the direct or Krylov evaluation's linear system takes (checked before building it).
std::uint64_t linear_system_bytes(const Model& model, Evaluation method);

// precision_limit: the tolerance is below what double precision can certify for this model
// (the rounding allowance in the bound alone exceeds it); the result is as good as it gets.
enum class Status { converged, iteration_limit, sweep_limit, precision_limit, interrupted };
const char* to_string(Status s);

struct Progress {
  const char* method;
  std::uint64_t iteration, sweeps;
  double residual, bound, seconds;
  std::uint64_t changed;  // policy entries changed in the last improvement (AP-PI)
};

// Which Progress reports to pass on: at most ten a second (a property's sweeps of a small model
// come millions a second), none before `after` seconds. A report whose seconds go back (the
// next method of a comparison, the next phase of a property) starts afresh. The CLI's
// --progress line (after 1 s) and Python's progress callback (from the first report) use it.
class ProgressRate {
public:
  explicit ProgressRate(double after = 0.0) : after_(after) {}
  bool due(double seconds) {
    if (seconds < after_ || (passed_ && seconds >= last_ && seconds < last_ + 0.1)) return false;
    last_ = seconds;
    passed_ = true;
    return true;
  }

private:
  double after_, last_ = 0.0;
  bool passed_ = false;
};

// How a property check reads Limits::tolerance (docs/algorithms.md, "Stopping rule of property
// solves"). absolute: every phase-0 enclosure [lo, hi] has hi - lo <= tolerance. relative (Storm's
// and PRISM's --relative): per state, hi - lo <= tolerance * lo where lo > 0, <= tolerance * |hi|
// where hi < 0, and lo == hi where the enclosure holds 0. The discounted solvers certify an
// absolute bound only: a relative request without a property is refused (RequestError).
enum class ToleranceKind { absolute, relative };
const char* to_string(ToleranceKind k);
// The widest enclosure of a value the rule accepts (0 where it needs lo == hi).
double allowed_width(ToleranceKind kind, double tolerance, double lo, double hi);

// What bounds a solve: one struct inside every options struct (SolveOptions,
// EvaluationOptions, StandardPiOptions, BaselineOptions), handed on whole to the solvers a
// solver calls. Each solver's header says which fields do not apply to it.
struct Limits {
  double tolerance = 1e-8;  // target for the certified bound
  ToleranceKind tolerance_kind = ToleranceKind::absolute;  // property checks only (above)
  // Caps, never overridden; unset: derived from the tolerance and gamma^L (default_caps).
  std::optional<std::uint64_t> max_iterations;  // improvements or value-iteration cycles
  std::optional<std::uint64_t> max_sweeps;      // evaluation cycles over the whole solve
  unsigned threads = 0;            // 0: OpenMP default
  std::uint64_t memory_limit = 0;  // bytes; 0: default_memory_limit()
  const std::atomic<bool>* stop = nullptr;        // set asynchronously to interrupt
  std::function<void(const Progress&)> progress;  // once per outer iteration (evaluation: per cycle)

  std::uint64_t memory_bytes() const { return memory_limit_or_default(memory_limit); }
};
// Limits{} with another tolerance: the default of an options struct whose solver targets it.
inline Limits limits_with_tolerance(double tolerance) {
  Limits l;
  l.tolerance = tolerance;
  return l;
}

// How a solve ended, inside every result. `converged()` is the status, not a second field.
struct Outcome {
  Status status = Status::iteration_limit;
  double error_bound = 0.0;  // the result's certified bound (each result says on what)
  std::uint64_t iterations = 0, sweeps = 0;
  double seconds = 0.0;
  bool converged() const { return status == Status::converged; }
};

inline constexpr double kDefaultTieTolerance = 1e-12;  // relative; improvement keeps ties (no cycling)

struct SolveOptions {
  Limits limits;
  Evaluation evaluation = Evaluation::automatic;  // AP-PI only
  double tie_tolerance = kDefaultTieTolerance;    // AP-PI only
  std::optional<std::uint64_t> initial_policy_seed;  // random pi^0 (Algorithm 1); AP-PI only
  // Action elimination in the improvement (docs/algorithms.md): skips candidates proved never
  // optimal; the policy (up to ties) and the certified bound do not depend on it. AP-PI only;
  // off by default until its bookkeeping costs less than the rows it saves (docs/algorithms.md).
  bool elimination = false;
};

// The options of evaluate_policy: it has no improvement step, hence no ties and no pi^0.
struct EvaluationOptions {
  Limits limits;
  Evaluation evaluation = Evaluation::automatic;
};

// The evaluation an AP-PI solve under `options` runs: its limits and its method.
inline EvaluationOptions evaluation_options(const SolveOptions& options) {
  return {options.limits, options.evaluation};
}

// Throws std::invalid_argument naming each option that AP-VI does not use (a non-automatic
// evaluation, a tie tolerance other than the default, an initial-policy seed): it would
// otherwise be ignored without a word. Every AP-VI entry point calls it.
void check_ap_vi_options(const SolveOptions& options);

// The caps a solve runs under. default_caps: the L-cycles that value iteration from zero needs
// to certify the tolerance at contraction gamma^L (worst case, with a margin), for iterations;
// times the cycles one evaluation needs to reach double precision, for sweeps.
struct SolveCaps {
  std::uint64_t iterations = 0, sweeps = 0;
};
SolveCaps default_caps(const Model& model, double tolerance);
// The same from the figures it depends on (an engine that holds only part of the model passes
// the global ones, so that every part runs under the same caps).
SolveCaps default_caps(double discount, std::uint32_t period, double max_abs_reward, double tolerance);
SolveCaps solve_caps(SolveCaps defaults, const Limits& limits);
// L-cycles (steps when period = 1) that value iteration from zero needs, in the worst case and
// with a margin, to certify `target`; the one formula behind every default cap.
std::uint64_t cycles_to_certify(double discount, std::uint32_t period, double max_abs_reward,
                                double target);
SolveCaps solve_caps(const Model& model, const Limits& limits);  // explicit caps win

struct IterationRecord {
  std::uint64_t iteration, sweeps, changed;
  double residual, bound, seconds;
  // AP-PI: where this iteration's seconds went (the evaluation's include its copy of the
  // policy's rows, select_rows; the certificate's only when the policy is stable: its bound
  // from the improvement pass, or a cycle of its own once elimination has removed candidates).
  double evaluation_seconds = 0.0, selection_seconds = 0.0, improvement_seconds = 0.0, certificate_seconds = 0.0;
};

struct SolveResult {
  std::string method;
  Outcome outcome;             // error_bound: certified bound on max_s |V(s) - V*(s)|
  std::vector<double> values;  // V(s) at phase 0
  double objective = 0.0;      // sum_s initial(s) V(s)
  PeriodicPolicy policy;
  SolveCaps caps;              // the caps this solve ran under
  EvaluationChoice evaluation; // the evaluation AP-PI ran (automatic resolved), and why
  double evaluation_seconds = 0.0, improvement_seconds = 0.0;  // parts of outcome.seconds
  std::vector<IterationRecord> history;
  WorkCounts work;             // what the phase operators did during this solve (serial solvers only)
  // AP-PI with elimination (serial): the candidates proved never optimal, per phase t one
  // Elimination::bytes_per_state-byte mask per state (bit a: action a); empty otherwise.
  std::vector<std::vector<std::uint8_t>> eliminated;
};

struct EvaluationResult {
  Outcome outcome;             // error_bound: certified bound on max_s |V(s) - V^pi(s)|
  std::vector<double> values;  // V^pi(s) at phase 0
  double objective = 0.0;
  ValueTables tables;
};

// Memory the solvers need besides the model; checked against the limit before allocating.
std::uint64_t value_table_bytes(const Model& model);
std::uint64_t solver_bytes(const Model& model, const Limits& limits, bool elimination = false);  // AP-PI's masks with `elimination`

SolveResult solve_ap_pi(const Model& model, const SolveOptions& options = {});
SolveResult solve_ap_vi(const Model& model, const SolveOptions& options = {});
EvaluationResult evaluate_policy(const Model& model, const PeriodicPolicy& policy,
                                 const EvaluationOptions& options = {});
// The same solvers on operators built by the caller (their thread count is used, limits.threads
// ignored), for instance a PhaseOperators subclass; the memory check is the caller's.
SolveResult solve_ap_pi(const PhaseOperators& ops, const SolveOptions& options = {});
SolveResult solve_ap_vi(const PhaseOperators& ops, const SolveOptions& options = {});
EvaluationResult evaluate_policy(const PhaseOperators& ops, const PeriodicPolicy& policy,
                                 const EvaluationOptions& options = {});

// Lower-level evaluation used by AP-PI: improves `W` in place until its certified bound is at
// most `tolerance`, spending at most `sweep_budget` cycles. The sweeps read `workspace`'s copy of
// the policy's rows (a local one if null) where it is the policy's (AP-PI's pass wrote it), else one
// select_rows makes where it pays and fits in memory_limit beside the model and the tables. `on_cycle`, when set, sees the
// step after every cycle (evaluate_policy's progress).
struct EvaluationStep {
  Status status;
  double bound;        // on max |W_0 - W_0^pi|, i.e. on the values
  double table_bound;  // on every table W_t
  double residual;     // max |W_0 new - old| of the last cycle
  std::uint64_t sweeps;
  double contraction = 1.0;  // the last cycle's half-width over the one before (1: unknown)
  double selection_seconds = 0.0;  // spent copying the policy's rows (select_rows)
};
EvaluationStep evaluate_in_place(const PhaseOperators& ops, const PeriodicPolicy& policy,
                                 ValueTables& W, Evaluation method, double tolerance,
                                 std::uint64_t sweep_budget, const std::atomic<bool>* stop,
                                 std::uint64_t memory_limit = 0);
// The same with the caller's workspace (ops.workspace()) and a resolved choice (probe
// included), for solver loops.
EvaluationStep evaluate_in_place(const PhaseOperators& ops, const PeriodicPolicy& policy,
                                 ValueTables& W, const EvaluationChoice& choice, double tolerance,
                                 std::uint64_t sweep_budget, const std::atomic<bool>* stop,
                                 std::uint64_t memory_limit, PhaseOperators::Workspace& ws,
                                 const std::function<void(const EvaluationStep&)>& on_cycle = {});

}  // namespace apsolve
