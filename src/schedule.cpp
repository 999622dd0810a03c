#include "apsolve/schedule.hpp"

#include <numeric>
#include <string>
#include <stdexcept>

#include <fmt/format.h>

#include "apsolve/limits.hpp"

namespace apsolve {

Schedule::Schedule(std::vector<std::uint32_t> sizes, std::vector<std::uint32_t> persistence)
    : sizes_(std::move(sizes)), persistence_(std::move(persistence)) {
  if (sizes_.empty()) throw std::invalid_argument("at least one action factor is required");
  if (sizes_.size() != persistence_.size())
    throw std::invalid_argument("one persistence per factor is required");
  if (sizes_.size() > kMaxFactors)
    throw std::invalid_argument(fmt::format("{} factors exceed the limit of {}", sizes_.size(),
                                            kMaxFactors));
  std::uint64_t actions = 1, period = 1;
  for (std::size_t k = 0; k < sizes_.size(); ++k) {
    if (sizes_[k] == 0) throw std::invalid_argument(fmt::format("factor {} has no values", k));
    if (persistence_[k] == 0)
      throw std::invalid_argument(fmt::format("factor {} has persistence 0", k));
    actions = mul_sat(actions, sizes_[k]);
    if (actions > kMaxActions)
      throw std::invalid_argument(
          fmt::format("the joint action count exceeds the limit of {}: the first {} factor(s) already give {}",
                      kMaxActions, k + 1, actions == UINT64_MAX ? std::string("more than 2^64") : std::to_string(actions)));
    period = mul_sat(period / std::gcd(period, std::uint64_t{persistence_[k]}), persistence_[k]);
    if (period > kMaxPeriod)
      throw std::invalid_argument(fmt::format(
          "the period L = lcm(persistence) exceeds the limit of {}: the first {} persistence(s) already give L = {}",
          kMaxPeriod, k + 1, period == UINT64_MAX ? std::string("more than 2^64") : std::to_string(period)));
  }
  num_actions_ = static_cast<std::uint32_t>(actions);
  period_ = static_cast<std::uint32_t>(period);
  stride_.assign(sizes_.size(), 1);
  for (std::size_t k = sizes_.size() - 1; k-- > 0;) stride_[k] = stride_[k + 1] * sizes_[k + 1];
}

std::uint64_t Schedule::free_mask(std::uint32_t phase) const {
  std::uint64_t mask = 0;
  for (std::uint32_t k = 0; k < num_factors(); ++k)
    if (is_free(k, phase)) mask |= std::uint64_t{1} << k;
  return mask;
}

std::uint32_t Schedule::free_count(std::uint32_t phase) const {
  std::uint32_t n = 1;
  for (std::uint32_t k = 0; k < num_factors(); ++k)
    if (is_free(k, phase)) n *= sizes_[k];
  return n;
}

std::uint32_t Schedule::fixed_count(std::uint32_t phase) const {
  return num_actions_ / free_count(phase);
}

std::uint32_t Schedule::encode(std::span<const std::uint32_t> digits) const {
  std::uint32_t a = 0;
  for (std::uint32_t k = 0; k < num_factors(); ++k) a += digits[k] * stride_[k];
  return a;
}

void Schedule::decode(std::uint32_t action, std::span<std::uint32_t> digits) const {
  for (std::uint32_t k = 0; k < num_factors(); ++k) digits[k] = digit(action, k);
}

// Both parts are mixed-radix numbers over a subset of factors, first factor most significant:
// walk factors from last to first, accumulating a running radix per subset.
std::uint32_t Schedule::fixed_part(std::uint32_t phase, std::uint32_t action) const {
  std::uint32_t x = 0, radix = 1;
  for (std::uint32_t k = num_factors(); k-- > 0;)
    if (!is_free(k, phase)) x += digit(action, k) * radix, radix *= sizes_[k];
  return x;
}

std::uint32_t Schedule::free_part(std::uint32_t phase, std::uint32_t action) const {
  std::uint32_t f = 0, radix = 1;
  for (std::uint32_t k = num_factors(); k-- > 0;)
    if (is_free(k, phase)) f += digit(action, k) * radix, radix *= sizes_[k];
  return f;
}

std::uint32_t Schedule::compose(std::uint32_t phase, std::uint32_t fixed,
                                std::uint32_t free) const {
  std::uint32_t a = 0;
  for (std::uint32_t k = num_factors(); k-- > 0;) {
    std::uint32_t& part = is_free(k, phase) ? free : fixed;
    a += (part % sizes_[k]) * stride_[k];
    part /= sizes_[k];
  }
  return a;
}

void Schedule::fixed_part_table(std::uint32_t phase, std::vector<std::uint32_t>& fixed_of) const {
  fixed_of.resize(num_actions_);
  // Odometer over the digits: O(|A|) amortised instead of O(|A| m).
  std::vector<std::uint32_t> weight(num_factors(), 0);
  std::uint32_t radix = 1;
  for (std::uint32_t k = num_factors(); k-- > 0;)
    if (!is_free(k, phase)) weight[k] = radix, radix *= sizes_[k];
  std::vector<std::uint32_t> d(num_factors(), 0);
  std::uint32_t x = 0;
  for (std::uint32_t a = 0; a < num_actions_; ++a) {
    fixed_of[a] = x;
    for (std::uint32_t k = num_factors(); k-- > 0;) {
      if (++d[k] < sizes_[k]) { x += weight[k]; break; }
      x -= weight[k] * (sizes_[k] - 1);
      d[k] = 0;
    }
  }
}

void Schedule::compose_tables(std::uint32_t phase, std::vector<std::uint32_t>& fixed_base,
                              std::vector<std::uint32_t>& free_offset) const {
  const std::uint32_t nf = free_count(phase), nx = num_actions_ / nf;
  fixed_base.resize(nx);
  free_offset.resize(nf);
  for (std::uint32_t x = 0; x < nx; ++x) fixed_base[x] = compose(phase, x, 0);
  for (std::uint32_t f = 0; f < nf; ++f) free_offset[f] = compose(phase, 0, f);
}

void PhaseTables::fill(const Schedule& schedule, std::uint32_t t) {
  phase = t;
  free_count = schedule.free_count(t);
  fixed_count = schedule.num_actions() / free_count;
  schedule.fixed_part_table(t, fixed_of);
  schedule.compose_tables(t, fixed_base, free_offset);
}

}  // namespace apsolve
