// The persistence schedule (Definition 1, Eq. 4): the one place that knows which action
// factors are free at a phase, how a joint action splits into its fixed and free parts,
// and the projection Gamma_{t,abar}(a').
//
// Joint actions are mixed-radix numbers, first factor most significant:
//   index = sum_k a_k * prod_{j>k} n_j.
// At phase t factor k is free iff t mod c_k == 0. The fixed part of an action at phase t is
// the mixed-radix number formed by its fixed factors (in factor order), the free part the one
// formed by its free factors; compose() inverts the split. All of this is index arithmetic,
// O(m) per call, never a loop over A.
#pragma once
#include <cstdint>
#include <span>
#include <vector>

namespace apsolve {

class Schedule {
public:
  Schedule() = default;
  // Throws std::invalid_argument for a zero size or persistence, too many factors, |A| over
  // kMaxActions, or L = lcm(c) over kMaxPeriod (checked without overflow).
  Schedule(std::vector<std::uint32_t> sizes, std::vector<std::uint32_t> persistence);

  std::uint32_t num_factors() const { return static_cast<std::uint32_t>(sizes_.size()); }
  std::uint32_t num_actions() const { return num_actions_; }
  std::uint32_t period() const { return period_; }  // L
  const std::vector<std::uint32_t>& sizes() const { return sizes_; }
  const std::vector<std::uint32_t>& persistence() const { return persistence_; }

  bool is_free(std::uint32_t factor, std::uint32_t phase) const {
    return phase % persistence_[factor] == 0;
  }
  std::uint64_t free_mask(std::uint32_t phase) const;  // bit k set iff factor k is free
  std::uint32_t free_count(std::uint32_t phase) const;   // F_t = prod of n_k over free k
  std::uint32_t fixed_count(std::uint32_t phase) const;  // X_t = |A| / F_t

  // prod_{j>k} n_j: what one step of factor k's digit adds to a joint action.
  std::uint32_t stride(std::uint32_t factor) const { return stride_[factor]; }
  std::uint32_t digit(std::uint32_t action, std::uint32_t factor) const {
    return (action / stride_[factor]) % sizes_[factor];
  }
  std::uint32_t encode(std::span<const std::uint32_t> digits) const;
  void decode(std::uint32_t action, std::span<std::uint32_t> digits) const;

  std::uint32_t fixed_part(std::uint32_t phase, std::uint32_t action) const;
  std::uint32_t free_part(std::uint32_t phase, std::uint32_t action) const;
  std::uint32_t compose(std::uint32_t phase, std::uint32_t fixed, std::uint32_t free) const;

  // Gamma_{t,prev}(proposed) of Eq. 4: free factors from `proposed`, fixed ones from `prev`.
  std::uint32_t project_action(std::uint32_t phase, std::uint32_t prev,
                               std::uint32_t proposed) const {
    return compose(phase, fixed_part(phase, prev), free_part(phase, proposed));
  }

  // Tables for hot loops, filled into caller-owned buffers (no allocation if reserved):
  //   fixed_of[a]    = fixed_part(phase, a)        for every joint action a (size |A|)
  //   fixed_base[x]  = compose(phase, x, 0)        (size X_t)
  //   free_offset[f] = compose(phase, 0, f)        (size F_t)
  // so that compose(phase, x, f) == fixed_base[x] + free_offset[f].
  void fixed_part_table(std::uint32_t phase, std::vector<std::uint32_t>& fixed_of) const;
  void compose_tables(std::uint32_t phase, std::vector<std::uint32_t>& fixed_base,
                      std::vector<std::uint32_t>& free_offset) const;

private:
  std::vector<std::uint32_t> sizes_, persistence_, stride_;
  std::uint32_t num_actions_ = 1, period_ = 1;
};

// Per-phase tables for one phase, reused across sweeps (allocated once by the solver).
struct PhaseTables {
  std::uint32_t phase = 0, fixed_count = 1, free_count = 1;
  std::vector<std::uint32_t> fixed_of;     // |A|
  std::vector<std::uint32_t> fixed_base;   // X_t
  std::vector<std::uint32_t> free_offset;  // F_t
  void fill(const Schedule& schedule, std::uint32_t phase);
};

}  // namespace apsolve
