// The baselines by name (docs/cli.md, "Baselines and --compare"): the one list that the CLI's
// --method and --compare, the Python bindings and the tests go through.
#include <stdexcept>
#include <string>
#include <vector>

#include "apsolve/baselines.hpp"

namespace apsolve {

const std::vector<std::string>& baseline_names() {
  static const std::vector<std::string> names{"exhaustive", "augmented", "augmented-history",
                                              "naive", "stationary"};
  return names;
}

BaselineResult solve_baseline(const std::string& name, const Model& model,
                              const BaselineOptions& options) {
  if (name == "exhaustive") return solve_exhaustive(model, options);
  if (name == "augmented") return solve_augmented(model, options);
  if (name == "augmented-history") return solve_augmented_history(model, options);
  if (name == "naive") return solve_naive(model, options);
  if (name == "stationary") return solve_stationary(model, options);
  throw std::invalid_argument("unknown baseline " + name);
}

}  // namespace apsolve
