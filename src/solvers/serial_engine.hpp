// The serial engine of the solver loops (solvers/loops.hpp): the PhaseOperators' cycles on the
// caller's workspace, and reductions that are the identity (one process holds every row). Its
// evaluation cycles stream the copy select_rows made of the policy's rows (ws.selected) when
// that copy fits in `rows_budget` bytes, for as long as the policy is not changed through it.
#pragma once
#include "apsolve/operators.hpp"
#include "solvers/certify.hpp"

namespace apsolve {

class SerialEngine {
public:
  static constexpr bool kFinishInterrupted = true;  // the bound is reported however a solve ends
  SerialEngine(const PhaseOperators& ops, PhaseOperators::Workspace& ws, std::uint64_t rows_budget = 0)
      : ops_(ops), ws_(ws), rows_budget_(rows_budget) {}

  const PhaseOperators& local() const { return ops_; }
  std::uint32_t owned_states() const { return ops_.model().num_states(); }
  double max(double x) const { return x; }
  std::uint64_t sum(std::uint64_t x) const { return x; }
  bool any(bool x) const { return x; }
  double max_abs(std::span<const double> v) const { return max_abs_table(v); }
  double max_abs(const ValueTables& W) const { return max_abs_tables(W); }
  double rounding_allowance(double scale) const { return ops_.rounding_allowance(scale); }
  void select_rows(const PeriodicPolicy& pi) {
    if (selected_for_ == &pi) return;  // still the copy of this policy (a probe made it)
    selected_for_ = rows_budget_ && ops_.select_rows(pi, ws_.selected, rows_budget_) ? &pi : nullptr;
  }
  ChangeRange evaluation_cycle(const PeriodicPolicy& pi, ValueTables& W) {
    return ops_.evaluation_cycle(pi, W, ws_, selected_for_ == &pi ? &ws_.selected : nullptr);
  }
  ChangeRange optimal_cycle(ValueTables& W) { return ops_.optimal_cycle(W, ws_); }
  SweepStats improve_phase(std::uint32_t t, ValueTables& W, PeriodicPolicy& pi, double tie, bool keep_incumbent) {
    if (selected_for_ == &pi) selected_for_ = nullptr;
    return ops_.improve_phase(t, W, pi, tie, keep_incumbent, ws_);
  }
  void settle_elimination(double threshold) { ops_.settle_elimination(ws_, threshold); }
  bool reports() const { return true; }

private:
  const PhaseOperators& ops_;
  PhaseOperators::Workspace& ws_;
  std::uint64_t rows_budget_;
  const PeriodicPolicy* selected_for_ = nullptr;  // the policy ws_.selected was copied from
};

}  // namespace apsolve
