// What the solvers allocate beside the model, checked against the memory limit before they do.
// (The linear systems' share is linear_system_bytes, in linear_system.cpp.)
#include "apsolve/limits.hpp"
#include "apsolve/solvers.hpp"

namespace apsolve {

std::uint64_t value_table_bytes(const Model& model) {
  const std::uint64_t entries = TableLayout(model.schedule, model.num_states()).entries();
  return mul_sat(entries, 8 + 4);  // one double value and one policy entry each
}

std::uint64_t solver_bytes(const Model& model, const Limits& limits, bool elimination) {
  return add_sat(value_table_bytes(model),
                 PhaseOperators::workspace_bytes(model, limits.threads ? limits.threads : 2, elimination));
}

}  // namespace apsolve
