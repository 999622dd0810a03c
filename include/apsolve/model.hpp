// The FA-MDP: states, action factors with persistences, row-grouped CSR transitions P,
// expected rewards R(s,a), initial distribution and discount.
#pragma once
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "apsolve/schedule.hpp"

namespace apsolve {

// Row-grouped CSR: the rows of state s are group_start[s] .. group_start[s+1]-1, contiguous;
// row r holds the successors column[row_start[r] .. row_start[r+1]) with probabilities in
// value[]. Column indices are 32-bit, row offsets 64-bit. The same structure carries the
// FA-MDP (every group has |A| rows, row = s*|A| + a) and the baselines' MDPs.
//
// The arrays are private so that every matrix keeps its invariants: offsets start at 0, never
// decrease and end at the row / entry counts; columns name a group (a state); probabilities
// are finite and not negative, each row sums to 1 within kProbabilitySumTolerance and lists
// distinct successors. from_arrays and TransitionBuilder check them; the loaders, which check
// the same rules as the entries stream in (with their own file locations), and code that edits
// a checked matrix use from_checked_arrays.
class TransitionMatrix {
public:
  struct Arrays {
    std::vector<std::uint64_t> group_start{0};
    std::vector<std::uint64_t> row_start{0};
    std::vector<std::uint32_t> column;
    std::vector<double> value;
  };

  TransitionMatrix() = default;  // no states
  // Checks every invariant above; throws InputError (file "transition matrix") at the first
  // violation, at /group_start/s, /row_start/r, /rows/r or /rows/r/entries/k.
  // `available` (Model::available, empty: every row) names the rows that must be empty instead.
  static TransitionMatrix from_arrays(Arrays arrays, const std::vector<bool>& available = {});
  // No O(nnz) check: only for arrays whose invariants the caller has already checked (the
  // loaders) or kept (copies, slices and renumberings of a checked matrix). The columns of
  // a row range (ModelRows) and of an MPI slice name states past num_states(): the model's
  // other states, and the slice's ghosts.
  static TransitionMatrix from_checked_arrays(Arrays arrays);
  // Gives the arrays back and leaves the matrix empty, for code that edits a checked matrix.
  Arrays release() &&;

  const std::vector<std::uint64_t>& group_start() const { return a_.group_start; }
  const std::vector<std::uint64_t>& row_start() const { return a_.row_start; }
  const std::vector<std::uint32_t>& column() const { return a_.column; }
  const std::vector<double>& value() const { return a_.value; }

  std::uint32_t num_states() const { return static_cast<std::uint32_t>(a_.group_start.size() - 1); }
  std::uint64_t num_rows() const { return a_.row_start.size() - 1; }
  std::uint64_t nnz() const { return a_.column.size(); }
  std::uint64_t group_size(std::uint32_t s) const { return a_.group_start[s + 1] - a_.group_start[s]; }
  std::uint64_t row_length(std::uint64_t r) const { return a_.row_start[r + 1] - a_.row_start[r]; }
  std::uint64_t max_row_length() const { return max_row_length_; }  // 0 without rows
  // Sum over groups of the group's longest row: room for any one row of every group.
  std::uint64_t longest_rows() const { return longest_rows_; }
  // Every group's rows have one length (so any choice of one row per group takes longest_rows()).
  bool uniform_groups() const { return uniform_groups_; }
  std::uint64_t bytes() const;  // memory held by the four arrays

private:
  explicit TransitionMatrix(Arrays arrays);
  Arrays a_;
  std::uint64_t max_row_length_ = 0, longest_rows_ = 0;
  bool uniform_groups_ = true;
};

// Appends rows state by state, for code that builds a matrix (generators, tests, the
// baselines' derived MDPs); finish() checks it as from_arrays does.
class TransitionBuilder {
public:
  void reserve(std::uint64_t states, std::uint64_t rows, std::uint64_t nnz);
  // Adds one row to the current state group.
  void add_row(std::span<const std::pair<std::uint32_t, double>> successors);
  void add_entry(std::uint32_t column, double probability);  // streaming form of add_row
  void end_row();
  void end_state();  // closes the current group
  TransitionMatrix finish(const std::vector<bool>& available = {});
  // No check, as from_checked_arrays: for loaders that checked the entries as they arrived.
  TransitionMatrix finish_checked();

private:
  TransitionMatrix::Arrays a_;
};

struct Factor {
  std::string name;
  std::vector<std::string> values;  // value names ("0".."n-1" when the file gave a count)
  std::uint32_t persistence = 1;
};

// A named set of states (fa-mdp/1 `labels`), the atoms of a property's state formulas.
struct Label {
  std::string name;
  std::vector<std::uint32_t> states;  // ascending, distinct
};

struct Model {
  std::string name, description;
  double discount = 0.0;
  // false: the model has no discount (no `discount` key, or exactly 1): it answers undiscounted
  // properties only, and the discounted objective is refused (contract, "Labels and properties").
  bool has_discount = true;
  std::vector<Label> labels;  // the model's own; "init" and "deadlock" are predefined elsewhere
  std::vector<std::string> states;
  std::vector<Factor> factors;
  Schedule schedule;             // derived from factors
  TransitionMatrix transitions;  // row s*|A| + a
  std::vector<double> reward;    // R(s,a), one entry per row
  std::vector<double> initial;   // one probability per state
  // Availability of the (state, joint action) pairs (contract: a rule with "next": null).
  // Empty: every pair is available, and a model without a mask pays nothing; else one bit
  // per row. An unavailable row keeps its place in the CSR, empty, with reward 0, so row
  // s*|A| + a stays the index everywhere; every state keeps at least one available row.
  std::vector<bool> available;

  std::uint32_t num_states() const { return static_cast<std::uint32_t>(states.size()); }
  std::uint32_t num_actions() const { return schedule.num_actions(); }
  std::uint32_t period() const { return schedule.period(); }
  std::uint64_t row(std::uint32_t s, std::uint32_t a) const {
    return std::uint64_t{s} * num_actions() + a;
  }
  bool has_mask() const { return !available.empty(); }
  bool is_available(std::uint64_t row) const { return available.empty() || available[row]; }
  // Rebuilds `schedule` from `factors`.
  void rebuild_schedule();
  // Throws std::logic_error when the arrays are inconsistent (sizes, stochastic rows).
  void check_consistency(double tolerance = 1e-9) const;
  // Human-readable joint action, e.g. "(1,on)".
  std::string action_label(std::uint32_t action) const;
  std::uint64_t bytes() const;
};

// The persistence rule under a mask (contract, "next": null; docs/algorithms.md, "State-
// dependent choices"): at phase t in state s with held fixed part x, the candidates are the
// available actions whose fixed part is x; where there is none, the hold is released and every
// available action of s is a candidate. O(F_t) per call, for code outside the hot loops.
bool hold_released(const Model& model, std::uint32_t t, std::uint32_t s, std::uint32_t x);
bool is_candidate(const Model& model, std::uint32_t t, std::uint32_t s, std::uint32_t x, std::uint32_t a);
// The candidates of (t, s, x) in the rule's order, into `out`: compose(t, x, f) for the free
// parts f = 0 .. F_t - 1 that are available, or, where the hold is released, every available
// action of s in index order. Without a mask: compose(t, x, 0 .. F_t - 1). O(F_t) or O(|A|).
void candidates(const Model& model, std::uint32_t t, std::uint32_t s, std::uint32_t x,
                std::vector<std::uint32_t>& out);
// The action the rule executes for a proposal q at (t, s, x): Eq. 4's Gamma (x with q's free
// part) where that is available; where the hold is released, q itself if available; else the
// lowest-index candidate. Without a mask it is Gamma; a candidate proposal runs as itself.
std::uint32_t executed_action(const Model& model, std::uint32_t t, std::uint32_t s, std::uint32_t x,
                              std::uint32_t q);

// Default names "0".."n-1".
std::vector<std::string> index_names(std::uint64_t n);

}  // namespace apsolve
