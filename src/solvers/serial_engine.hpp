// The serial engine of the solver loops (solvers/loops.hpp): the PhaseOperators' cycles on the
// caller's workspace, and reductions that are the identity (one process holds every row). Its
// evaluation cycles stream the copy of the policy's rows in ws.selected: the one an improvement
// pass wrote as it chose the rows (where every group's longest row fits in `rows_budget`
// bytes), or one select_rows makes where it fits and the cycles still to run repay it, for as
// long as the policy is not changed through it. Either way the cycles compute the same numbers (the
// same kernel over the same rows in the same order); only their speed differs.
#pragma once
#include "apsolve/operators.hpp"
#include "solvers/certify.hpp"

namespace apsolve {

// What a copy of the policy's rows costs and saves, in cycles over the model's rows, from the
// 10^5- and 10^6-state random models (5 actions, 20 successors; bench/results/evaluation-sweep.md):
// a cycle over the copy takes 0.5-0.7 of one over the model's rows; the copy takes 0.7-0.8 of
// such a cycle into the arrays of an earlier copy, and about 6 into fresh memory, whose first
// touch is what costs (a solve's first copy).
inline constexpr double kCopySavingPerCycle = 0.4;
inline constexpr double kCopyCost = 0.8, kFreshCopyCost = 6.0;
// The improvement pass copies its choices where the evaluations contract by at least this
// much per cycle (gamma^L; so many cycles that the first copy's fresh memory is repaid). At
// 10^7 states (bench/results/ladder.md, run 15) L = 1, gamma = 0.9 (15 cycles after the first
// pass) saved a third of every sweep; L = 2 (0.81: 6 cycles, a copy twice as large) lost.
inline constexpr double kPassCopyModulus = 0.85;

// The rule: copy when `cycles` more cycles repay it; `always` copies regardless (tests).
enum class RowCopy { when_it_pays, always };

class SerialEngine {
public:
  static constexpr bool kFinishInterrupted = true;  // the bound is reported however a solve ends
  SerialEngine(const PhaseOperators& ops, PhaseOperators::Workspace& ws, std::uint64_t rows_budget = 0,
               RowCopy rule = RowCopy::when_it_pays)
      : ops_(ops), ws_(ws), rows_budget_(rows_budget), rule_(rule) {}

  const PhaseOperators& local() const { return ops_; }
  std::uint32_t owned_states() const { return ops_.model().num_states(); }
  double max(double x) const { return x; }
  std::uint64_t sum(std::uint64_t x) const { return x; }
  bool any(bool x) const { return x; }
  double max_abs(std::span<const double> v) const { return max_abs_table(v); }
  double max_abs(const ValueTables& W) const { return max_abs_tables(W); }
  double rounding_allowance(double scale) const { return ops_.rounding_allowance(scale); }
  void select_rows(const PeriodicPolicy& pi, double cycles) {
    if (selected_for_ == &pi || refused_for_ == &pi || !rows_budget_) return;  // copied, or over budget
    const double cost = ws_.selected.phase.empty() ? kFreshCopyCost : kCopyCost;
    if (rule_ == RowCopy::when_it_pays && cycles * kCopySavingPerCycle < cost) return;
    const bool copied = ops_.select_rows(pi, ws_.selected, rows_budget_);
    (copied ? selected_for_ : refused_for_) = &pi;
    if (copied) ++ws_.work.row_copies;
  }
  ChangeRange evaluation_cycle(const PeriodicPolicy& pi, ValueTables& W) {
    if (selected_for_ != &pi && checked_for_ != &pi) {  // the pass that chose pi may have copied its rows
      checked_for_ = &pi;
      if (ws_.selected.of(pi)) selected_for_ = &pi;
    }
    return ops_.evaluation_cycle(pi, W, ws_, selected_for_ == &pi ? &ws_.selected : nullptr);
  }
  ChangeRange optimal_cycle(ValueTables& W) { return ops_.optimal_cycle(W, ws_); }
  SweepStats improve_phase(std::uint32_t t, ValueTables& W, PeriodicPolicy& pi, double tie, bool keep_incumbent) {
    changing(pi);
    return ops_.improve_phase(t, W, pi, tie, keep_incumbent, ws_);
  }
  // The pass writes the rows it chooses into ws.selected where they fit in the budget and the
  // evaluations are long (kPassCopyModulus): the evaluation after it sweeps the copy from its
  // first cycle.
  SweepStats improve_optimal_phase(std::uint32_t t, ValueTables& W, PeriodicPolicy& pi, double tie) {
    changing(pi);
    ws_.copy_choices = rows_budget_ != 0 && ops_.contraction_modulus() >= kPassCopyModulus &&
                       ops_.pass_copy_bytes() <= rows_budget_;
    const SweepStats st = ops_.improve_optimal_phase(t, W, pi, tie, ws_);
    if (ws_.copy_choices && t == 0) ++ws_.work.row_copies;  // the pass's last phase: pi's rows copied
    ws_.copy_choices = false;
    return st;
  }
  bool settle_elimination(double threshold) { return ops_.settle_elimination(ws_, threshold); }
  bool reports() const { return true; }

private:
  void changing(const PeriodicPolicy& pi) {  // the copy of pi's rows is stale once pi changes
    if (selected_for_ == &pi) selected_for_ = nullptr;
    if (refused_for_ == &pi) refused_for_ = nullptr;
    if (checked_for_ == &pi) checked_for_ = nullptr;
  }
  const PhaseOperators& ops_;
  PhaseOperators::Workspace& ws_;
  std::uint64_t rows_budget_;
  RowCopy rule_;
  const PeriodicPolicy* selected_for_ = nullptr;  // the policy ws_.selected was copied from
  const PeriodicPolicy* refused_for_ = nullptr;   // the policy whose copy exceeded the budget
  const PeriodicPolicy* checked_for_ = nullptr;   // the policy ws_.selected was compared with
};

}  // namespace apsolve
