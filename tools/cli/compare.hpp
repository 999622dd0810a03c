// apsolve's baseline methods (--method exhaustive|augmented|...) and --compare, which runs
// AP-PI and every baseline that fits the budget and prints one table (docs/cli.md).
#pragma once
#include <cstdint>
#include <string>

#include "apsolve/baselines.hpp"
#include "apsolve/model.hpp"
#include "cli/common.hpp"

namespace apsolve::cli {

struct BaselineRun {
  std::string model_path, output;
  bool quiet = false;
  std::string dot;     // --dot FILE, empty: none
  std::string report;  // --report FILE.html, empty: none
  std::size_t show = 10;
  bool progress = false;  // --progress: the progress line even when stderr is no terminal
};

// One baseline (request.method): prints a summary, writes ap-solution/1 with the method's extras.
int run_baseline(const Model& model, const Request& request, const BaselineRun& run);
// AP-PI and every baseline under the same request (its budget bounds them all); `run.output`
// gets the rows as JSON.
int run_compare(const Model& model, const Request& request, const BaselineRun& run);

}  // namespace apsolve::cli
