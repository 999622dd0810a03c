// What proofs-check reports: the table on stdout, the JSON report (--output) and the
// counterexample files.
#pragma once
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "models.hpp"
#include "properties.hpp"

namespace proofs {

struct PropertyResult {
  std::string name, statement;
  std::uint64_t models = 0;
  Tally tally;
  std::string counterexample_model;  // label of the (shrunk) model that fails
  std::string counterexample_file;   // written fa-mdp/1 file, empty when none
  std::uint32_t shrink_tries = 0;
  double seconds = 0.0;
  struct Failing {  // a model with violations: its label, how many, its first (unshrunk)
    std::string label, first;
    std::uint64_t violations = 0;
  };
  std::vector<Failing> failing;  // every failing model, in the family's order
  std::vector<std::string> more_files;  // --counterexamples N: the 2nd .. Nth files
};

struct RunInfo {
  std::uint64_t seed = 1;
  std::uint32_t random_models = 0, shipped_models = 0;
  bool inject_fault = false;
  std::string mutant;  // empty: the real solver
  double seconds = 0.0;
};

// "Theorem 3 / Corollary 2" -> "theorem-3-corollary-2": the file-name part of a property.
std::string slug(const std::string& name);
std::string format_margin(double margin);

void print_table(std::FILE* out, const std::vector<PropertyResult>& results);
nlohmann::json report_json(const std::vector<PropertyResult>& results, const RunInfo& info);

// Writes the model as proofs-check-counterexample-<slug>.json under `dir` (the k-th of a
// property, k > 1: -<slug>-k.json); returns the path.
// `violation` (what fails on this model) goes into the model's description.
// What --replay needs to rerun the violation exactly; stored at the end of the written model's
// description after kReplayMarker (the fa-mdp/1 format itself is not extended).
struct Replay {
  std::string property, label, mutant, violation;
  std::uint64_t seed = 1, draw_seed = 0;
  bool inject_fault = false;
  std::string model_name;  // the model's own name (properties may read it), restored on replay
};
inline constexpr const char* kReplayMarker = "proofs-check-replay/1 ";
std::filesystem::path write_counterexample(const ModelCase& c, const PropertyResult& result, const Replay& replay,
                                           const std::filesystem::path& dir, std::uint32_t k = 1);
// The replay record of a counterexample file's description; throws std::invalid_argument.
Replay read_replay(const std::string& description);

}  // namespace proofs
