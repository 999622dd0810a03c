// The c-persistent operators of Sec. 3 over value tables, built on the one backup kernel.
//
// Value tables (their layout: apsolve/table_layout.hpp): W_t[s * X_t + x] = Q_t(s, a) for the
// action a that phase t takes in state s when the previous action's fixed part at phase t is x:
// pi_t's choice for evaluation (Eq. 5, Corollary 1) or the best free part for the optimality
// operator (Eq. 11).
// Q_t = T_t W_{(t+1) mod L} is formed row by row and never stored whole, so memory is the
// transitions plus sum_t |S| X_t doubles (X_0 = 1: W_0 is V).
#pragma once
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <limits>
#include <vector>

#include "apsolve/model.hpp"
#include "apsolve/policy.hpp"
#include "apsolve/schedule.hpp"
#include "apsolve/table_layout.hpp"

namespace apsolve {

// The range [low, high] of new - old over a table that a phase wrote (empty: low > high).
struct ChangeRange {
  double low = std::numeric_limits<double>::infinity();
  double high = -std::numeric_limits<double>::infinity();
  void add(double d) { low = std::min(low, d), high = std::max(high, d); }
  bool empty() const { return low > high; }
  double residual() const { return empty() ? 0.0 : std::max(high, -low); }  // max |new - old|
};

// What one cycle's change d = W_0 new - old in [low, high] certifies (Theorem 1 for H^pi,
// Lemma 2 for H*; both are monotone and move constants by gamma^L): the fixed point lies in
// W_0 new + gamma^L [low, high] / (1 - gamma^L), and every table W_t, computed from W_0 old,
// within gamma^(L-t) [low, high] / (1 - gamma^L) of its own. Centred on the middle of that
// range (centre_tables), the error is the half-width: the span of d, not its largest entry,
// decides the bound, so constant errors cost nothing and well-mixing chains certify in a few
// cycles. `rounding` is the operators' rounding allowance. The one place every solver (serial
// and MPI) and the baselines turn a change into a bound.
struct CycleBound {
  double bound = 0.0;        // >= ||W_0 new - fixed point|| once centred: gamma^L w / (1 - gamma^L) + rounding
  double table_bound = 0.0;  // >= ||W_t - fixed point|| for every centred table (and W_0 old): w / (1 - gamma^L) + rounding
  double centre = 0.0;       // (low + high) / 2 / (1 - gamma^L): W_t moves by gamma^(L-t) of it (W_0 new: gamma^L)
  bool precision_limit = false;  // rounding dominates the bound: more cycles cannot tighten it
};
CycleBound certified_bound(double contraction_modulus, const ChangeRange& change, double rounding);
// Moves every table to the middle of its certified range: W_t += gamma^(L-t) centre for
// t = 1..L-1, W_0 += gamma^L centre (W_0 is the cycle's newest table).
void centre_tables(ValueTables& W, double discount, double centre);

struct SweepStats {
  ChangeRange change;        // W_t new - old over the table written
  std::uint64_t changed = 0;  // policy entries changed (improvement only)
  double max_gain = 0.0;      // max over entries of best - incumbent (improvement only)
  std::uint64_t entries = 0;     // transition entries the phase's backups read
  std::uint64_t candidates = 0;  // Q values its maxima compared (optimal phase, improvement)
  // Improvement under action elimination: entries and candidates it did not compute, because
  // they were proved never optimal (entries + eliminated_entries is the full nnz).
  std::uint64_t eliminated_entries = 0, eliminated_candidates = 0;
};

// The work of the phase calls made with one workspace, as counted in their loops, so that
// the complexity remark after Eq. 8 (O(|S||A| nnz-per-row) per phase, AP-PI linear in L)
// can be checked against what ran, not against a formula.
struct WorkCounts {
  std::uint64_t evaluation_phases = 0, optimal_phases = 0, improvement_phases = 0;
  std::uint64_t evaluation_entries = 0, optimal_entries = 0, improvement_entries = 0;
  std::uint64_t candidates = 0;  // optimal and improvement phases together
  std::uint64_t improvement_candidates = 0;  // the improvement phases' share of candidates
  // Improvement phases under action elimination: what they skipped (docs/algorithms.md).
  std::uint64_t eliminated_entries = 0, eliminated_candidates = 0;
  // Copies of a policy's rows made for the evaluation (select_rows, or an improvement pass
  // copying its choices; SerialEngine's rule).
  std::uint64_t row_copies = 0;
};

// Action elimination (docs/algorithms.md, "Action elimination"): per phase t and state s one
// bit per action a, i.e. per candidate (fixed part of a, free part of a) of Eq. 8, set once a
// is proved never optimal there (Q*_t(s, a) < W*_t(s, x)). An improvement pass records in
// `pending` each candidate's gap below its entry's best (a byte, solvers/elimination.hpp);
// settle_elimination sets the bits of the gaps that the pass's own enclosure of W* proves.
// Between passes a gap code stays a lower bound on the candidate's gap below its entry's best:
// a later pass that does not read the candidate's row lowers it by skip_allowance ("Action
// elimination", step 5: rows proved not to be this pass's choice are skipped too).
struct Elimination {
  std::uint32_t bytes_per_state = 0;  // ceil(|A| / 8); 0: elimination is off
  double threshold = std::numeric_limits<double>::infinity();  // the last pass's (information)
  std::vector<std::vector<std::uint8_t>> eliminated, pending;  // per phase: |S| bytes_per_state; |S||A| gap codes
  // Per phase, the last pass's choice of every entry (one bit per action, as `eliminated`), the
  // tie it chose under, and per table the values that pass read (a copy of W_u).
  std::vector<std::vector<std::uint8_t>> chosen;
  // A pass writes its codes here and then swaps them into `pending`, so that while it runs the
  // last pass's codes stay unchanged for every thread (a state's test reads those of states
  // ahead, which another thread may be deciding).
  std::vector<std::uint8_t> fresh;
  std::vector<double> last_tie;  // NaN: no pass yet
  bool any_eliminated = false;   // some candidate's bit is set (settle_elimination)
  ValueTables previous;
  bool enabled() const { return bytes_per_state != 0; }
};
struct RowSkips;  // which rows of a state an improvement pass skips (solvers/elimination.hpp)

// The rows a policy selects, copied phase by phase into row-grouped CSR: group s of phase t
// holds the X_t rows (s, pi_t(x, s)) in table order, with their rewards and the next phase's
// column offset of their action. The model's groups hold |A| rows each, so the sweep over the
// policy's rows skips through memory and the hardware prefetcher loses the stream at every
// row; over this copy the same backup kernel streams as the optimality backup does. Built
// once per policy, reused by all of its sweeps: by PhaseOperators::select_rows, or by the
// improvement pass that chose the policy (Workspace::copy_choices), which writes each row while
// it is in cache. Either way a phase's rows are a function of the actions recorded with them.
struct SelectedRows {
  struct Phase {
    TransitionMatrix rows;
    std::vector<double> reward;
    std::vector<std::uint32_t> next_fixed;  // next_phase's fixed_of[a] for the row's action a
    std::vector<std::uint32_t> actions;     // the pi_t these rows were copied from
  };
  std::vector<Phase> phase;  // empty: not built (the sweep reads the model's rows)
  // A pass's copy, where the model's groups have rows of different lengths: per state s, the
  // sum of the longest row of every state before s (where a thread's first state's rows go).
  std::vector<std::uint64_t> longest_before;
  // Whether these are pi's rows: every phase copied from pi's actions as they are now.
  bool of(const PeriodicPolicy& pi) const {
    if (phase.size() != pi.period()) return false;
    for (std::uint32_t t = 0; t < pi.period(); ++t)
      if (phase[t].actions != pi.actions[t]) return false;
    return true;
  }
};

// The solvers (AP-PI, AP-VI, evaluation, certification) see the schedule and the operators
// only through this class. Its extension points are virtual so that a solver can be assembled
// from other parts; proofs-check/mutants.cpp does so to show that its properties catch known
// faults. Virtual calls happen once per phase, never per row.
class PhaseOperators {
public:
  // `columns` (0: |S|) is the number of states the value tables hold. A distributed rank builds
  // its model from its own rows and numbers columns owned states first, then ghosts (states of
  // other ranks); the operators write rows 0..|S|-1 and only read the ghost rows.
  PhaseOperators(const Model& model, unsigned threads, std::uint32_t columns = 0);
  virtual ~PhaseOperators() = default;
  PhaseOperators(const PhaseOperators&) = delete;
  PhaseOperators& operator=(const PhaseOperators&) = delete;

  // The sweeps' scratch, passed explicitly so that one const PhaseOperators can serve several
  // solves at once (each with its own): a |A| row buffer per thread, and the copy of W_t that a
  // phase sweeps from when it reads its own table (L = 1). Made once per solve by workspace();
  // the sweeps allocate nothing and throw std::invalid_argument on a workspace too small.
  struct Workspace {
    std::vector<double> rows;     // threads * |A|
    std::vector<double> scratch;  // columns doubles when L = 1
    SelectedRows selected;        // evaluate_in_place's copy of the policy's rows, reused per solve
    // improve_optimal_phase(t) also writes the rows it chooses into `selected` (phase t of
    // select_rows(pi)); at most pass_copy_bytes() (SerialEngine's rule sets it).
    bool copy_choices = false;
    Elimination elimination;      // off unless enable_elimination (AP-PI)
    WorkCounts work;              // what the phase calls made with this workspace did
  };
  Workspace workspace() const;

  const Model& model() const { return *model_; }
  std::uint32_t period() const { return model_->period(); }
  // The shapes of the tables and policies these operators read and write; it makes and checks them.
  const TableLayout& layout() const { return layout_; }
  unsigned threads() const { return threads_; }
  // The workspace's bytes; the elimination masks only where `elimination` (enable_elimination) is on.
  static std::uint64_t workspace_bytes(const Model& model, unsigned threads, bool elimination = false);

  // The schedule as the operators use it. next_phase is the head of Eq. 5, Q_t = T_t W_{(t+1) mod L};
  // phase_tables(t) the free/fixed split of Eq. 4 at phase t; contraction_modulus the gamma^L of
  // Theorem 1 and Lemma 2 that turns a residual into a certified bound.
  virtual std::uint32_t next_phase(std::uint32_t t) const { return (t + 1) % period(); }
  virtual const PhaseTables& phase_tables(std::uint32_t t) const { return tables_[class_of_[t]]; }
  virtual double contraction_modulus() const;
  std::uint32_t fixed_count(std::uint32_t t) const { return phase_tables(t).fixed_count; }

  // W_t <- select(T_t^pi W_{t+1}): evaluation backup of phase t (Eq. 5). `rows`, when given,
  // must be select_rows(pi): the same backup, read from the contiguous copy.
  virtual SweepStats evaluate_phase(std::uint32_t t, const PeriodicPolicy& pi, ValueTables& W,
                                    Workspace& ws, const SelectedRows* rows = nullptr) const;
  // Copies the rows pi selects into `rows` (reusing its capacity) unless that copy would take
  // more than max_bytes; returns whether it did (rows left empty otherwise).
  bool select_rows(const PeriodicPolicy& pi, SelectedRows& rows, std::uint64_t max_bytes) const;
  // The bytes an improvement pass's copy of its choices holds (Workspace::copy_choices): a
  // select_rows copy with room for the longest row of every group.
  std::uint64_t pass_copy_bytes() const;
  // W_t <- max_free(T_t W_{t+1}): optimality backup (Eq. 11).
  virtual SweepStats optimal_phase(std::uint32_t t, ValueTables& W, Workspace& ws) const;
  // pi_t(x, s) <- argmax_f Q_t(s, compose(t, x, f)) with Q_t = T_t W_{t+1} (Eq. 8, factored:
  // one max over the free part per (state, fixed part), O(|S||A|)). Under a mask, Q_t is -inf
  // at unavailable pairs, and an (s, x) without an available free part takes the max over the
  // state's row (the hold released, once per state: still O(|S||A|)). The one tie rule
  // (src/solvers/reduction.hpp): the incumbent stays unless beaten by more than `tie`;
  // otherwise the lowest index within `tie` of the max wins. W is not modified. Returns in
  // `change` the range of max_free Q_t - W_t (what an optimality backup would change).
  virtual SweepStats improve_phase(std::uint32_t t, const ValueTables& W, PeriodicPolicy& pi,
                                   double tie, bool keep_incumbent, Workspace& ws) const;
  // improve_phase (incumbent kept) and optimal_phase in one reduction: pi_t from Q_t = T_t W_{t+1}
  // as improve_phase chooses it, then W_t <- max_free Q_t as optimal_phase writes it (with
  // L = 1 both read the snapshot of W_0). Called for t = L-1, ..., 0 it is AP-PI's improvement
  // pass and an optimality cycle at once (docs/algorithms.md, "The improvement pass"): phase
  // 0's `change` is then optimal_cycle's, G* W_0 - W_0. Elimination as in improve_phase.
  // With ws.copy_choices, phase t of ws.selected becomes select_rows(pi)'s, bit for bit.
  virtual SweepStats improve_optimal_phase(std::uint32_t t, ValueTables& W, PeriodicPolicy& pi, double tie,
                                           Workspace& ws) const;
  // Action elimination for the improve_phase calls made with `ws` (docs/algorithms.md): a
  // pass skips the rows of the candidates proved never optimal and of those proved not to be
  // its own max or choice (the incumbent's row is always read: the pass's result is the full
  // pass's), and records the gaps of all; settle_elimination(ws, elimination_threshold(...))
  // after the pass over all phases eliminates those the pass proved. optimal_phase never eliminates anything.
  void enable_elimination(Workspace& ws) const;
  // The gap below the best Q_t(s, .) beyond which a candidate is never optimal, from the
  // enclosure of W* - Y that one improvement pass over all phases gives, Y the tables its
  // phases read: `delta` is the range of max_free Q_t - Y_t over every phase and entry (for
  // the fused pass of improve_optimal_phase, t = L-1 .. 0, phase 0's change: the other phases
  // wrote what the next one read), `table_bound` the evaluation's bound on |W - W^pi|,
  // `rounding` rounding_allowance(max |Y|).
  // Virtual: proofs-check's over-eager mutant overrides it.
  virtual double elimination_threshold(const ChangeRange& delta, double table_bound, double rounding) const;
  // How far a candidate's gap below its entry's incumbent can shrink between two passes over
  // phase t: `moved` is the range of W_{t+1} now - as the last pass read it, `last_tie` that
  // pass's tie, `rounding` rounding_allowance(max |W|). A row whose recorded gap minus this
  // exceeds the pass's tie is not read (it can be neither the max nor the choice). Virtual:
  // proofs-check's over-eager mutant overrides it.
  virtual double skip_allowance(const ChangeRange& moved, double last_tie, double rounding) const;
  // Eliminates the candidates whose recorded gap (rounded down) exceeds `threshold`, this
  // pass's elimination_threshold. Returns whether any candidate is eliminated (by this or an
  // earlier pass): from then on a pass's maxima skip those rows, so they are not G*'s.
  bool settle_elimination(Workspace& ws, double threshold) const;
  // Eq. 8 as the paper writes it: for every previous action abar (all |A| of them), the max
  // over all |A| proposals a' of Q_t(s, Gamma_{t,abar}(a')): O(|S||A|^2). For benchmarks and
  // for checking the factored version; returns the same policy.
  SweepStats improve_phase_plain(std::uint32_t t, const ValueTables& W, PeriodicPolicy& pi,
                                 Workspace& ws) const;
  // The full table Q_t = T_t W_{t+1} (|S||A| doubles), for checks and tests.
  virtual void q_table(std::uint32_t t, const ValueTables& W, std::vector<double>& Q) const;

  // One L-cycle t = L-1, ..., 0 (Gauss-Seidel over phases); returns the range of W_0 new - old,
  // which the gamma^L contraction (Theorem 1 / Lemma 2) turns into a bound (certified_bound).
  ChangeRange evaluation_cycle(const PeriodicPolicy& pi, ValueTables& W, Workspace& ws,
                          const SelectedRows* rows = nullptr) const;
  ChangeRange optimal_cycle(ValueTables& W, Workspace& ws) const;

  // The same with a workspace of their own, allocated per call: for tests, tools and checks,
  // not for solver loops.
  SweepStats evaluate_phase(std::uint32_t t, const PeriodicPolicy& pi, ValueTables& W) const {
    Workspace ws = workspace();
    return evaluate_phase(t, pi, W, ws);
  }
  SweepStats optimal_phase(std::uint32_t t, ValueTables& W) const {
    Workspace ws = workspace();
    return optimal_phase(t, W, ws);
  }
  SweepStats improve_phase(std::uint32_t t, const ValueTables& W, PeriodicPolicy& pi, double tie,
                           bool keep_incumbent = true) const {
    Workspace ws = workspace();
    return improve_phase(t, W, pi, tie, keep_incumbent, ws);
  }
  SweepStats improve_optimal_phase(std::uint32_t t, ValueTables& W, PeriodicPolicy& pi, double tie) const {
    Workspace ws = workspace();
    return improve_optimal_phase(t, W, pi, tie, ws);
  }
  SweepStats improve_phase_plain(std::uint32_t t, const ValueTables& W, PeriodicPolicy& pi) const {
    Workspace ws = workspace();
    return improve_phase_plain(t, W, pi, ws);
  }
  ChangeRange evaluation_cycle(const PeriodicPolicy& pi, ValueTables& W, const SelectedRows* rows = nullptr) const {
    Workspace ws = workspace();
    return evaluation_cycle(pi, W, ws, rows);
  }
  ChangeRange optimal_cycle(ValueTables& W) const {
    Workspace ws = workspace();
    return optimal_cycle(W, ws);
  }

  // Allowance for floating-point rounding in a certified bound on tables of size `scale`.
  double rounding_allowance(double scale) const;

private:
  // `snap` (L = 1: the table the phase reads and writes) is first copied into ws.scratch by
  // the same threads, so the phase reads the copy race-free.
  template <class RowFn>
  SweepStats for_states(Workspace& ws, RowFn&& fn, std::span<const double> snap = {}) const;
  template <class EntryFn>
  SweepStats reduce_phase(std::uint32_t t, const double* Wn, Workspace& ws, EntryFn&& entry,
                          const RowSkips* skips = nullptr, std::span<const double> snap = {}) const;
  // improve_phase's choice backend on reduce_phase. Tables = const ValueTables reads W only
  // (improve_phase); Tables = ValueTables (improve_optimal_phase) adds optimal_phase's write of
  // the max into W_t.
  template <class Tables>
  SweepStats choice_phase(std::uint32_t t, Tables& W, PeriodicPolicy& pi, double tie, bool keep_incumbent,
                          Workspace& ws) const;

  const Model* model_;
  unsigned threads_;
  TableLayout layout_;
  std::vector<std::uint32_t> class_of_;  // phase -> distinct free-mask class
  std::vector<PhaseTables> tables_;
  std::uint64_t max_row_nnz_ = 0;
  double max_abs_reward_ = 0.0;
  double modulus_ = 1.0;  // gamma^L
  // 0, 1, ..., |A| - 1 with a mask (else empty): the candidates where a hold is released.
  std::vector<std::uint32_t> every_action_;
  const double* snapshot(std::span<const double> table, Workspace& ws) const;  // ws.scratch, checked
  void check_phase(std::uint32_t t, const ValueTables& W, const PeriodicPolicy* pi) const;
  std::uint64_t q_row(const PhaseTables& next, std::uint32_t s, const double* Wn, double* q) const;
  void q_row_surviving(const PhaseTables& next, std::uint32_t s, const double* Wn, const RowSkips& skips, bool local,
                       double* q, SweepStats& st) const;
  // The range of W_u - previous[u] (ws.elimination) and max |W_u|, then previous[u] = W_u.
  ChangeRange advance_previous(std::uint32_t u, const ValueTables& W, Workspace& ws, double& scale) const;
};

}  // namespace apsolve
