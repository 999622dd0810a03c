// The HTML report (docs/cli.md, "apsolve report"): one self-contained page from a model and an
// ap-solution/1 — summary, convergence (per iteration and per evaluation cycle), the periodic
// policy per phase (and per step for a step-bounded property), the induced chain, the values,
// and optionally a --compare table and a simulation with the distribution of its returns. Every plot is inline SVG
// written here (deterministic, no script needed to see it, no network); the only script is a
// few lines that filter the policy table. Large models are sampled, never dumped, so the page
// stays within a few MB whatever the model's size (ReportOptions bounds each part).
#pragma once
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apsolve/format.hpp"
#include "apsolve/model.hpp"
#include "apsolve/output_file.hpp"
#include "apsolve/simulation.hpp"

namespace apsolve {

// What the page shows besides the model and the solution.
struct ReportExtras {
  std::string model_path, solution_path;  // named in the summary; "" leaves them out
  // An ap-compare/1 document (apsolve MODEL --compare -o FILE; docs/cli.md): null, no
  // comparison section. A row that breaks it throws InputError(compare_source, pointer, ...).
  nlohmann::json compare;
  std::string compare_source = "compare";
  std::optional<SimulationResult> simulation;
  std::uint64_t simulation_seed = 0;      // shown with the simulation
};

// The bounds that keep a page small (a 10^6-state model: well under 3 MB).
struct ReportOptions {
  std::uint32_t table_states = 200;   // policy table rows: all states up to this, else a sample
  std::uint32_t table_phases = 64;    // policy and step columns, distribution charts (more: the first ones)
  std::uint32_t cell_entries = 6;     // per cell, (fixed part -> free choice) pairs shown
  std::uint32_t chain_nodes = 60;     // reached (phase, state) nodes drawn as a graph at most
  std::uint32_t chain_edges = 240;
  std::uint64_t chain_search_nodes = 200000;  // (phase, state, fixed part) nodes searched at most
  std::uint32_t value_bars = 60;      // states up to this: one bar each; more: profile + histogram
  std::uint32_t plot_points = 1500;   // per series (longer histories are thinned, the last kept)
  std::uint32_t distribution_bars = 12;  // free choices per phase chart (the rest summed as "other")
  std::uint64_t memory_limit = 0;     // reachability's graph (0: the default limit)
};

// The page, as bytes (UTF-8 HTML5).
std::string render_report(const Model& model, const Solution& solution, const ReportExtras& extras = {},
                          const ReportOptions& options = {});
// render_report written through OutputFile (atomic for a regular or new file).
void write_report(const Model& model, const Solution& solution, const ReportExtras& extras,
                  const std::filesystem::path& path, const OutputOptions& output = {},
                  const ReportOptions& options = {});

}  // namespace apsolve
