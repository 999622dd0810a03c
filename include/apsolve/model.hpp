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
struct TransitionMatrix {
  std::vector<std::uint64_t> group_start{0};
  std::vector<std::uint64_t> row_start{0};
  std::vector<std::uint32_t> column;
  std::vector<double> value;

  std::uint32_t num_states() const { return static_cast<std::uint32_t>(group_start.size() - 1); }
  std::uint64_t num_rows() const { return row_start.size() - 1; }
  std::uint64_t nnz() const { return column.size(); }
  std::uint64_t group_size(std::uint32_t s) const { return group_start[s + 1] - group_start[s]; }
  std::uint64_t bytes() const;  // memory held by the four arrays
};

// Appends rows state by state; used by the loader, the generators and the baselines.
class TransitionBuilder {
public:
  void reserve(std::uint64_t states, std::uint64_t rows, std::uint64_t nnz);
  // Adds one row to the current state group. Successors must be distinct.
  void add_row(std::span<const std::pair<std::uint32_t, double>> successors);
  void add_entry(std::uint32_t column, double probability);  // streaming form of add_row
  void end_row();
  void end_state();  // closes the current group
  TransitionMatrix finish();
  TransitionMatrix& matrix() { return m_; }

private:
  TransitionMatrix m_;
};

struct Factor {
  std::string name;
  std::vector<std::string> values;  // value names ("0".."n-1" when the file gave a count)
  std::uint32_t persistence = 1;
};

struct Model {
  std::string name, description;
  double discount = 0.0;
  std::vector<std::string> states;
  std::vector<Factor> factors;
  Schedule schedule;             // derived from factors
  TransitionMatrix transitions;  // row s*|A| + a
  std::vector<double> reward;    // R(s,a), one entry per row
  std::vector<double> initial;   // one probability per state

  std::uint32_t num_states() const { return static_cast<std::uint32_t>(states.size()); }
  std::uint32_t num_actions() const { return schedule.num_actions(); }
  std::uint32_t period() const { return schedule.period(); }
  std::uint64_t row(std::uint32_t s, std::uint32_t a) const {
    return std::uint64_t{s} * num_actions() + a;
  }
  // Rebuilds `schedule` from `factors`.
  void rebuild_schedule();
  // Throws std::logic_error when the arrays are inconsistent (sizes, stochastic rows).
  void check_consistency(double tolerance = 1e-9) const;
  // Human-readable joint action, e.g. "(1,on)".
  std::string action_label(std::uint32_t action) const;
  std::uint64_t bytes() const;
};

// Default names "0".."n-1".
std::vector<std::string> index_names(std::uint64_t n);

}  // namespace apsolve
