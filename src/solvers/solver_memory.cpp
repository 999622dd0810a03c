// What the solvers allocate beside the model, checked against the memory limit before they do.
// (The linear systems' share is linear_system_bytes, in linear_system.cpp.)
#include "apsolve/limits.hpp"
#include "apsolve/solvers.hpp"

namespace apsolve {

std::uint64_t value_table_bytes(const Model& model) {
  std::uint64_t entries = 0;
  for (std::uint32_t t = 0; t < model.period(); ++t)
    entries = add_sat(entries, mul_sat(model.num_states(), model.schedule.fixed_count(t)));
  return mul_sat(entries, 8 + 4);  // one double value and one policy entry each
}

std::uint64_t solver_bytes(const Model& model, const Limits& limits) {
  return add_sat(value_table_bytes(model),
                 PhaseOperators::workspace_bytes(model, limits.threads ? limits.threads : 2));
}

}  // namespace apsolve
