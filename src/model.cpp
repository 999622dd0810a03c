#include "apsolve/model.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "apsolve/model_checks.hpp"

namespace apsolve {

std::uint64_t TransitionMatrix::bytes() const {
  return a_.group_start.capacity() * 8 + a_.row_start.capacity() * 8 + a_.column.capacity() * 4 +
         a_.value.capacity() * 8;
}

TransitionMatrix::TransitionMatrix(Arrays arrays) : a_(std::move(arrays)) {
  for (std::uint64_t s = 0; s + 1 < a_.group_start.size(); ++s) {
    std::uint64_t longest = 0;
    for (std::uint64_t r = a_.group_start[s]; r < a_.group_start[s + 1]; ++r) {
      const std::uint64_t n = row_length(r);
      uniform_groups_ = uniform_groups_ && (r == a_.group_start[s] || n == longest);
      longest = std::max(longest, n);
    }
    max_row_length_ = std::max(max_row_length_, longest), longest_rows_ += longest;
  }
  for (std::uint64_t r = a_.group_start.empty() ? 0 : a_.group_start.back(); r < num_rows(); ++r) max_row_length_ = std::max(max_row_length_, row_length(r));
}

TransitionMatrix TransitionMatrix::from_checked_arrays(Arrays arrays) { return TransitionMatrix(std::move(arrays)); }

TransitionMatrix::Arrays TransitionMatrix::release() && {
  max_row_length_ = 0, longest_rows_ = 0, uniform_groups_ = true;
  return std::exchange(a_, {});
}

namespace {

[[noreturn]] void matrix_error(std::string pointer, std::string problem) {
  throw InputError("transition matrix", std::move(pointer), std::move(problem));
}

// offsets[0] = 0, never decreasing, offsets.back() = end ("what" names the counted items).
void check_offsets(const std::vector<std::uint64_t>& offsets, std::string_view name, std::uint64_t end,
                   std::string_view what) {
  if (offsets.empty()) matrix_error(fmt::format("/{}", name), "the offsets must hold at least the first offset 0");
  if (offsets[0] != 0) matrix_error(fmt::format("/{}/0", name), fmt::format("the first offset must be 0, got {}", offsets[0]));
  for (std::uint64_t i = 1; i < offsets.size(); ++i)
    if (offsets[i] < offsets[i - 1])
      matrix_error(fmt::format("/{}/{}", name, i),
                   fmt::format("offsets must not decrease: {} after {}", offsets[i], offsets[i - 1]));
  if (offsets.back() != end)
    matrix_error(fmt::format("/{}/{}", name, offsets.size() - 1),
                 fmt::format("the last offset {} must equal the number of {} ({})", offsets.back(), what, end));
}

// The first entry of column[b, e) whose successor an earlier entry already names, as
// (entry, earlier entry) relative to b; nothing when the successors are distinct.
std::optional<std::pair<std::uint64_t, std::uint64_t>> repeated_successor(const std::uint32_t* column,
                                                                        std::uint64_t n) {
  bool increasing = true;
  for (std::uint64_t k = 1; k < n && increasing; ++k) increasing = column[k - 1] < column[k];
  if (increasing) return std::nullopt;  // the generators' and writers' order: no copy needed
  std::vector<std::pair<std::uint32_t, std::uint64_t>> sorted(n);
  for (std::uint64_t k = 0; k < n; ++k) sorted[k] = {column[k], k};
  std::sort(sorted.begin(), sorted.end());
  std::optional<std::pair<std::uint64_t, std::uint64_t>> first;
  for (std::uint64_t k = 1; k < n; ++k) {
    if (sorted[k].first != sorted[k - 1].first) continue;
    // sorted[k - 1] holds the run's first entry only at the run's second element.
    if (k >= 2 && sorted[k - 2].first == sorted[k].first) continue;
    if (!first || sorted[k].second < first->first) first = {{sorted[k].second, sorted[k - 1].second}};
  }
  return first;
}

}  // namespace

TransitionMatrix TransitionMatrix::from_arrays(Arrays a, const std::vector<bool>& available) {
  if (a.value.size() != a.column.size())
    matrix_error("/value", fmt::format("{} probabilities for {} columns", a.value.size(), a.column.size()));
  check_offsets(a.row_start, "row_start", a.column.size(), "entries");
  check_offsets(a.group_start, "group_start", a.row_start.size() - 1, "rows");
  const std::uint64_t states = a.group_start.size() - 1;
  for (std::uint64_t r = 0; r + 1 < a.row_start.size(); ++r) {
    const std::uint64_t b = a.row_start[r], n = a.row_start[r + 1] - b;
    if (!available.empty() && r < available.size() && !available[r]) {
      if (n != 0) matrix_error(fmt::format("/rows/{}", r), "an unavailable row must have no entries");
      continue;
    }
    double sum = 0.0;
    for (std::uint64_t k = 0; k < n; ++k) {
      const std::uint32_t c = a.column[b + k];
      if (c >= states)
        matrix_error(fmt::format("/rows/{}/entries/{}", r, k),
                     fmt::format("column {} is out of range: the matrix has {} states", c, states));
      if (std::string problem = probability_problem(a.value[b + k]); !problem.empty())
        matrix_error(fmt::format("/rows/{}/entries/{}", r, k), std::move(problem));
      sum += a.value[b + k];
    }
    if (const auto repeat = repeated_successor(a.column.data() + b, n))
      matrix_error(fmt::format("/rows/{}/entries/{}", r, repeat->first),
                   duplicate_successor_problem(std::to_string(a.column[b + repeat->first]), "this row", repeat->second));
    if (std::string problem = probability_sum_problem(sum, "the probabilities"); !problem.empty())
      matrix_error(fmt::format("/rows/{}", r), std::move(problem));
  }
  return TransitionMatrix(std::move(a));
}

void TransitionBuilder::reserve(std::uint64_t states, std::uint64_t rows, std::uint64_t nnz) {
  a_.group_start.reserve(states + 1);
  a_.row_start.reserve(rows + 1);
  a_.column.reserve(nnz);
  a_.value.reserve(nnz);
}

void TransitionBuilder::add_row(std::span<const std::pair<std::uint32_t, double>> successors) {
  for (const auto& [c, p] : successors) add_entry(c, p);
  end_row();
}

void TransitionBuilder::add_entry(std::uint32_t column, double probability) {
  a_.column.push_back(column);
  a_.value.push_back(probability);
}

void TransitionBuilder::end_row() { a_.row_start.push_back(a_.column.size()); }

void TransitionBuilder::end_state() { a_.group_start.push_back(a_.row_start.size() - 1); }

TransitionMatrix TransitionBuilder::finish(const std::vector<bool>& available) {
  return TransitionMatrix::from_arrays(std::exchange(a_, {}), available);
}

TransitionMatrix TransitionBuilder::finish_checked() {
  return TransitionMatrix::from_checked_arrays(std::exchange(a_, {}));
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
  if (has_discount ? !(discount >= 0.0 && discount < 1.0) : discount != 1.0)
    fail(has_discount ? "discount outside [0, 1)" : "a model without discount keeps discount = 1");
  for (const Label& l : labels)
    for (std::size_t i = 0; i < l.states.size(); ++i)
      if (l.states[i] >= S || (i > 0 && l.states[i] <= l.states[i - 1]))
        fail("label " + l.name + " does not list ascending distinct states");
  if (transitions.num_states() != S) fail("transition groups do not match the states");
  if (transitions.num_rows() != S * A) fail("transition rows are not |S|*|A|");
  if (reward.size() != S * A) fail("reward is not one entry per (state, action)");
  if (initial.size() != S) fail("initial distribution is not one entry per state");
  for (std::uint64_t s = 0; s <= S; ++s)
    if (transitions.group_start()[s] != s * A) fail("a state group does not hold |A| rows");
  if (has_mask() && available.size() != S * A) fail("the availability mask is not one bit per (state, action)");
  for (std::uint64_t s = 0; s < S && has_mask(); ++s) {
    bool any = false;
    for (std::uint64_t a = 0; a < A && !any; ++a) any = available[s * A + a];
    if (!any) fail(fmt::format("state {} has no available action", s));
  }
  for (std::uint64_t r = 0; r < S * A; ++r) {
    const TransitionMatrix& P = transitions;
    if (!is_available(r)) {
      if (P.row_length(r) != 0 || reward[r] != 0.0) fail(fmt::format("unavailable row {} is not empty with reward 0", r));
      continue;
    }
    double sum = 0.0;
    for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j) {
      if (P.column()[j] >= S) fail(fmt::format("row {} names state {}", r, P.column()[j]));
      if (!(P.value()[j] >= 0.0)) fail(fmt::format("row {} has a negative probability", r));
      sum += P.value()[j];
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
  return transitions.bytes() + reward.capacity() * 8 + initial.capacity() * 8 + available.capacity() / 8;
}

bool hold_released(const Model& model, std::uint32_t t, std::uint32_t s, std::uint32_t x) {
  if (!model.has_mask()) return false;
  const Schedule& sc = model.schedule;
  for (std::uint32_t f = 0, F = sc.free_count(t); f < F; ++f)
    if (model.is_available(model.row(s, sc.compose(t, x, f)))) return false;
  return true;
}

bool is_candidate(const Model& model, std::uint32_t t, std::uint32_t s, std::uint32_t x, std::uint32_t a) {
  if (!model.is_available(model.row(s, a))) return false;
  return model.schedule.fixed_part(t, a) == x || hold_released(model, t, s, x);
}

void candidates(const Model& model, std::uint32_t t, std::uint32_t s, std::uint32_t x,
                std::vector<std::uint32_t>& out) {
  const Schedule& sc = model.schedule;
  out.clear();
  for (std::uint32_t f = 0, F = sc.free_count(t); f < F; ++f)
    if (model.is_available(model.row(s, sc.compose(t, x, f)))) out.push_back(sc.compose(t, x, f));
  if (!out.empty()) return;
  for (std::uint32_t a = 0; a < sc.num_actions(); ++a)  // released (hold_released)
    if (model.is_available(model.row(s, a))) out.push_back(a);
}

std::uint32_t executed_action(const Model& model, std::uint32_t t, std::uint32_t s, std::uint32_t x,
                              std::uint32_t q) {
  const Schedule& sc = model.schedule;
  const std::uint32_t gamma = sc.compose(t, x, sc.free_part(t, q));
  if (model.is_available(model.row(s, gamma))) return gamma;
  const bool released = hold_released(model, t, s, x);
  if (released && model.is_available(model.row(s, q))) return q;
  for (std::uint32_t f = 0, F = sc.free_count(t); f < F && !released; ++f)
    if (const std::uint32_t a = sc.compose(t, x, f); model.is_available(model.row(s, a))) return a;
  for (std::uint32_t a = 0;; ++a)  // every state keeps an available action
    if (model.is_available(model.row(s, a))) return a;
}

std::vector<std::string> index_names(std::uint64_t n) {
  std::vector<std::string> names;
  names.reserve(n);
  for (std::uint64_t i = 0; i < n; ++i) names.push_back(std::to_string(i));
  return names;
}

}  // namespace apsolve
