// The models proofs-check runs on: a seeded family of random FA-MDPs made by make_random
// (so every failing model can be rebuilt smaller from its options) and the shipped models.
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "apsolve/generators.hpp"
#include "apsolve/model.hpp"

namespace proofs {

struct ModelCase {
  std::string label;                             // what the model is, for reports
  std::optional<apsolve::RandomOptions> recipe;  // set for random models: rebuilt when shrinking
  apsolve::Model model;
  std::uint32_t twist = 0;  // a model class make_random alone does not produce (models.cpp)
  // The seed of this model's random draws when it is not the recipe's (a replayed file).
  std::optional<std::uint64_t> draw_seed;
};

// `count` random models (2-8 states, 1-3 factors, L = 1..6); models.cpp lists the coverage.
std::vector<ModelCase> random_family(std::uint64_t seed, std::uint32_t count);
ModelCase make_case(const apsolve::RandomOptions& options, const std::string& prefix, std::uint32_t twist = 0);
std::string describe(const apsolve::RandomOptions& options);
// Two models large enough for the operators' parallel path (nnz >= 2^15): L = 2 and L = 1
// (the snapshot path of a phase that reads its own table).
std::vector<ModelCase> parallel_models(std::uint64_t seed);

// Every *.json under `dir`, loaded with load_model (sorted by name).
std::vector<ModelCase> shipped_models(const std::filesystem::path& dir);

// Smallest recipe that still violates: fewer states, then fewer factors, then fewer values,
// then fewer successors, each step keeping the first smaller model that still fails; then
// shrink_model on the result. `draw_seed` is the failing case's (kept, so the draws replay).
// `tries` counts the models checked.
ModelCase shrink(const ModelCase& failing, const std::function<bool(const ModelCase&)>& violates,
                 std::uint64_t draw_seed, std::uint32_t* tries = nullptr);
// shrink.cpp: edits of the failing model itself, each kept while it still violates: drop
// states (their incoming mass moves to another state), drop factors (fixed at value 0),
// lower gamma and the persistences, merge successors, round probabilities and rewards.
ModelCase shrink_model(const ModelCase& failing, const std::function<bool(const ModelCase&)>& violates,
                       std::uint64_t draw_seed, std::uint32_t& tries);

}  // namespace proofs
