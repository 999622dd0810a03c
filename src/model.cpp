#include "apsolve/model.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace apsolve {

std::uint64_t TransitionMatrix::bytes() const {
  return group_start.capacity() * 8 + row_start.capacity() * 8 + column.capacity() * 4 +
         value.capacity() * 8;
}

void TransitionBuilder::reserve(std::uint64_t states, std::uint64_t rows, std::uint64_t nnz) {
  m_.group_start.reserve(states + 1);
  m_.row_start.reserve(rows + 1);
  m_.column.reserve(nnz);
  m_.value.reserve(nnz);
}

void TransitionBuilder::add_row(std::span<const std::pair<std::uint32_t, double>> successors) {
  for (const auto& [c, p] : successors) add_entry(c, p);
  end_row();
}

void TransitionBuilder::add_entry(std::uint32_t column, double probability) {
  m_.column.push_back(column);
  m_.value.push_back(probability);
}

void TransitionBuilder::end_row() { m_.row_start.push_back(m_.column.size()); }

void TransitionBuilder::end_state() { m_.group_start.push_back(m_.row_start.size() - 1); }

TransitionMatrix TransitionBuilder::finish() {
  TransitionMatrix out = std::move(m_);
  m_ = TransitionMatrix{};
  return out;
}

void Model::rebuild_schedule() {
  std::vector<std::uint32_t> sizes, persistence;
  for (const Factor& f : factors) {
    sizes.push_back(static_cast<std::uint32_t>(f.values.size()));
    persistence.push_back(f.persistence);
  }
  schedule = Schedule(std::move(sizes), std::move(persistence));
}

void Model::check_consistency(double tolerance) const {
  const std::uint64_t S = num_states(), A = num_actions();
  auto fail = [](const std::string& what) { throw std::logic_error("inconsistent model: " + what); };
  if (!(discount >= 0.0 && discount < 1.0)) fail("discount outside [0, 1)");
  if (transitions.num_states() != S) fail("transition groups do not match the states");
  if (transitions.num_rows() != S * A) fail("transition rows are not |S|*|A|");
  if (reward.size() != S * A) fail("reward is not one entry per (state, action)");
  if (initial.size() != S) fail("initial distribution is not one entry per state");
  for (std::uint64_t s = 0; s <= S; ++s)
    if (transitions.group_start[s] != s * A) fail("a state group does not hold |A| rows");
  for (std::uint64_t r = 0; r < S * A; ++r) {
    double sum = 0.0;
    for (std::uint64_t j = transitions.row_start[r]; j < transitions.row_start[r + 1]; ++j) {
      if (transitions.column[j] >= S) fail(fmt::format("row {} names state {}", r, transitions.column[j]));
      if (!(transitions.value[j] >= 0.0)) fail(fmt::format("row {} has a negative probability", r));
      sum += transitions.value[j];
    }
    if (std::abs(sum - 1.0) > tolerance) fail(fmt::format("row {} sums to {}", r, sum));
    if (!std::isfinite(reward[r])) fail(fmt::format("row {} has a non-finite reward", r));
  }
}

std::string Model::action_label(std::uint32_t action) const {
  std::string out = "(";
  for (std::uint32_t k = 0; k < schedule.num_factors(); ++k) {
    if (k) out += ',';
    out += factors[k].values[schedule.digit(action, k)];
  }
  return out + ")";
}

std::uint64_t Model::bytes() const {
  return transitions.bytes() + reward.capacity() * 8 + initial.capacity() * 8;
}

std::vector<std::string> index_names(std::uint64_t n) {
  std::vector<std::string> names;
  names.reserve(n);
  for (std::uint64_t i = 0; i < n; ++i) names.push_back(std::to_string(i));
  return names;
}

}  // namespace apsolve
