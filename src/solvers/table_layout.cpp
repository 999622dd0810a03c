#include "apsolve/table_layout.hpp"

#include <random>
#include <stdexcept>

#include <fmt/format.h>

#include "apsolve/big_memory.hpp"
#include "apsolve/limits.hpp"

namespace apsolve {

TableLayout::TableLayout(const Schedule& schedule, std::uint32_t states, std::uint32_t columns)
    : schedule_(&schedule), states_(states), columns_(columns == 0 ? states : columns) {
  if (columns_ < states_)
    throw std::invalid_argument(fmt::format("{} table columns for {} states", columns_, states_));
  offset_.push_back(0);
  for (std::uint32_t t = 0; t < schedule.period(); ++t) {
    fixed_count_.push_back(schedule.fixed_count(t));
    // Saturating: a layout too large to allocate still reports its size to the memory checks.
    offset_.push_back(add_sat(offset_.back(), mul_sat(columns_, fixed_count_.back())));
  }
}

ValueTables TableLayout::zero_tables() const {
  ValueTables W;
  resize_big(W.data_, entries(), 0, BigAccess::gathered);  // zeros; the sweeps gather from it
  W.offset_ = offset_;
  return W;
}

PeriodicPolicy TableLayout::initial_policy() const {
  PeriodicPolicy pi;
  pi.actions.resize(period());
  for (std::uint32_t t = 0; t < period(); ++t) {
    const std::uint32_t X = fixed_count_[t];
    auto& table = pi.actions[t];
    table.resize(std::uint64_t{states_} * X);
    for (std::uint32_t x = 0; x < X; ++x) {
      const std::uint32_t a = schedule_->compose(t, x, 0);
      for (std::uint64_t s = 0; s < states_; ++s) table[s * X + x] = a;
    }
  }
  return pi;
}

PeriodicPolicy TableLayout::random_policy(std::uint64_t seed) const {
  std::mt19937_64 rng(seed);
  PeriodicPolicy pi = initial_policy();
  std::vector<std::uint32_t> fixed_base, free_offset;
  for (std::uint32_t t = 0; t < period(); ++t) {
    schedule_->compose_tables(t, fixed_base, free_offset);
    for (std::uint32_t& a : pi.actions[t]) a += free_offset[rng() % free_offset.size()];
  }
  return pi;
}

void TableLayout::check(const ValueTables& W) const {
  if (W.size() != period())
    throw std::invalid_argument(fmt::format("the value tables have {} phases, the period is {}", W.size(), period()));
  for (std::uint32_t t = 0; t < period(); ++t)
    if (W[t].size() != offset_[t + 1] - offset_[t])
      throw std::invalid_argument(fmt::format("value table {} has {} entries, expected {} ({} columns x {} fixed parts)",
                                              t, W[t].size(), offset_[t + 1] - offset_[t], columns_, fixed_count_[t]));
}

void TableLayout::make_available(const Model& model, PeriodicPolicy& pi) const {
  if (!model.has_mask()) return;
  check(pi, false);
  for (std::uint32_t t = 0; t < period(); ++t) {
    const std::uint32_t X = fixed_count_[t];
    for (std::uint32_t s = 0; s < states_; ++s)
      for (std::uint32_t x = 0; x < X; ++x) {
        std::uint32_t& a = pi.actions[t][std::uint64_t{s} * X + x];
        if (!is_candidate(model, t, s, x, a)) a = executed_action(model, t, s, x, a);
      }
  }
}

void TableLayout::check(const PeriodicPolicy& pi, bool entries, const Model* model) const {
  if (pi.period() != period())
    throw std::invalid_argument(fmt::format("the policy has {} phases, the period is {}", pi.period(), period()));
  for (std::uint32_t t = 0; t < period(); ++t) check_rule(t, pi.actions[t], entries, model);
}

void TableLayout::check_rule(std::uint32_t t, std::span<const std::uint32_t> table, bool entries,
                             const Model* model) const {
  const bool masked = model && model->has_mask();
  const std::uint32_t X = fixed_count_[t];
  if (table.size() != std::uint64_t{states_} * X)
    throw std::invalid_argument(fmt::format("phase {} has {} entries, expected {}", t, table.size(),
                                            std::uint64_t{states_} * X));
  // Once per evaluation (twice with its copy of the rows): no division per entry, and with
  // X = 1 (every factor free at t) every action's fixed part is 0, so that test is skipped.
  const std::uint32_t A = schedule_->num_actions();
  for (std::uint32_t st = 0; entries && st < states_; ++st)
    for (std::uint32_t x = 0; x < X; ++x) {
      const std::uint64_t i = std::uint64_t{st} * X + x;
      if (table[i] >= A)
        throw std::invalid_argument(fmt::format("phase {} entry {} is action {}, out of range", t, i, table[i]));
      if (masked && !model->is_available(model->row(st, table[i])))
        throw std::invalid_argument(fmt::format("phase {} entry {} is action {}, not available in state {}", t, i,
                                                table[i], model->states[st]));
      if (X > 1 && schedule_->fixed_part(t, table[i]) != x && !(masked && hold_released(*model, t, st, x)))
        throw std::invalid_argument(fmt::format(
            "phase {} entry {} changes a factor that is not free at that phase", t, i));
    }
}

}  // namespace apsolve
