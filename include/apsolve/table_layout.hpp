// The layout of the phase tables (Eq. 4-5): value table W_t and policy table pi_t both hold one
// entry per (state s, fixed part x of the previous action at phase t), at s * X_t + x, with
// X_t = schedule.fixed_count(t) (X_0 = 1: W_0 is V). TableLayout is the one place that knows
// these shapes: it makes zero tables and Algorithm 1's initial and random policies, and checks
// tables and policies handed in from outside.
//
// Value tables are one contiguous array, phase after phase, so that a linear solve of the
// L-cyclic system (Corollary 1) can use their storage as its unknown vector without copying.
#pragma once
#include <cstdint>
#include <span>
#include <vector>

#include "apsolve/model.hpp"
#include "apsolve/policy.hpp"
#include "apsolve/schedule.hpp"

namespace apsolve {

class TableLayout;

// W_0, ..., W_{L-1}; W[t] is a view of table t (W[t][s * X_t + x]), flat() all of them, and
// `for (auto table : W)` visits the views in phase order.
class ValueTables {
  template <class Tables>
  struct Phases {
    Tables* w;
    std::uint32_t t;
    auto operator*() const { return (*w)[t]; }
    Phases& operator++() { return ++t, *this; }
    bool operator==(const Phases& o) const { return t == o.t; }
  };

public:
  ValueTables() = default;  // no phases; assign a layout's zero_tables() before use
  Phases<ValueTables> begin() { return {this, 0}; }
  Phases<ValueTables> end() { return {this, size()}; }
  Phases<const ValueTables> begin() const { return {this, 0}; }
  Phases<const ValueTables> end() const { return {this, size()}; }
  std::uint32_t size() const { return static_cast<std::uint32_t>(offset_.empty() ? 0 : offset_.size() - 1); }
  std::span<double> operator[](std::uint32_t t) { return {data_.data() + offset_[t], offset_[t + 1] - offset_[t]}; }
  std::span<const double> operator[](std::uint32_t t) const {
    return {data_.data() + offset_[t], offset_[t + 1] - offset_[t]};
  }
  std::span<double> flat() { return data_; }
  std::span<const double> flat() const { return data_; }
  std::uint64_t offset(std::uint32_t t) const { return offset_[t]; }  // of W_t in flat()
  bool operator==(const ValueTables&) const = default;

private:
  friend class TableLayout;
  std::vector<double> data_;
  std::vector<std::uint64_t> offset_;  // L + 1 entries: table t is [offset_[t], offset_[t + 1])
};

class TableLayout {
public:
  // `columns` (0: `states`) is the number of rows a value table holds; a distributed rank
  // numbers its owned states first, then the ghosts it only reads. Policies hold `states` rows.
  // The schedule must outlive the layout.
  TableLayout(const Schedule& schedule, std::uint32_t states, std::uint32_t columns = 0);

  std::uint32_t period() const { return static_cast<std::uint32_t>(fixed_count_.size()); }
  std::uint32_t states() const { return states_; }
  std::uint32_t columns() const { return columns_; }
  std::uint32_t fixed_count(std::uint32_t t) const { return fixed_count_[t]; }  // X_t
  // Where W_t starts in ValueTables::flat(), and the entries of all value tables together.
  std::uint64_t offset(std::uint32_t t) const { return offset_[t]; }
  std::uint64_t entries() const { return offset_.back(); }
  std::uint64_t table_size(std::uint32_t t) const { return offset_[t + 1] - offset_[t]; }    // columns X_t
  std::uint64_t policy_size(std::uint32_t t) const { return std::uint64_t{states_} * fixed_count_[t]; }  // |S| X_t

  ValueTables zero_tables() const;
  // Algorithm 1's pi^0: pi_t(x, s) = compose(t, x, 0), the fixed factors kept, every free one 0.
  PeriodicPolicy initial_policy() const;
  // The fixed parts kept, a uniformly random free part per entry (a random pi^0).
  PeriodicPolicy random_policy(std::uint64_t seed) const;

  // Under a model's availability mask (Model::available; nothing without one): every entry
  // that is not a candidate of the persistence rule (hold_released, model.hpp) becomes the
  // lowest-index candidate, so that initial_policy() and random_policy() are executable.
  void make_available(const Model& model, PeriodicPolicy& pi) const;

  // Throw std::invalid_argument naming the first mismatch: the phase count, a table's size, or
  // (policies, `entries` = true) an action out of range or not keeping the fixed part it is
  // stored under; with a masked `model`, an unavailable action, or one that changes the held
  // values where an available action keeps them. The sizes alone cost O(L); the entries
  // O(sum_t |S| X_t), and O(F_t) more per entry whose hold is released.
  void check(const ValueTables& W) const;
  void check(const PeriodicPolicy& pi, bool entries = true, const Model* model = nullptr) const;
  // The same for one decision rule of phase t (a policy table, or a step's rule of a bounded
  // property's StepPolicy).
  void check_rule(std::uint32_t t, std::span<const std::uint32_t> rule, bool entries = true,
                  const Model* model = nullptr) const;

private:
  const Schedule* schedule_;
  std::uint32_t states_, columns_;
  std::vector<std::uint32_t> fixed_count_;
  std::vector<std::uint64_t> offset_;  // L + 1 entries, in value-table entries
};

}  // namespace apsolve
