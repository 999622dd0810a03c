// Explicit models of PRISM and Storm (contract, "Explicit models of PRISM and Storm";
// docs/formats.md): a transition file (.tra) and optional labels, state rewards, transition
// rewards and state names, each dialect detected from the content, each optionally gzip-compressed
// (a name ending in .gz). The files are read line by line into the row-grouped CSR; no document
// is held.
#pragma once
#include <cstdint>
#include <filesystem>
#include <span>

#include "apsolve/format.hpp"
#include "apsolve/model.hpp"

namespace apsolve {

struct ExplicitFiles {
  std::filesystem::path transitions;                     // .tra (PRISM or Storm)
  std::filesystem::path labels, state_rewards, transition_rewards, states;  // empty: none
};

// The model: one action factor "action" whose values are the action labels where every choice
// has one and choice j carries the same label in every state, else the indices "0".."k-1";
// R(s,a) = state reward of s + expected transition reward of (s,a); labels from the .lab file
// ("init" and "deadlock" included); initial distribution uniform over the "init" states (state 0
// without one); no discount. A state with another number of choices than state 0 is refused
// (state-dependent choices are not supported yet). Every malformed line throws
// InputError(file, "line N", problem).
Model load_explicit_model(const ExplicitFiles& files, const LoadOptions& options = {});

// True for a path ending in .tra or .tra.gz (the CLI's test for an explicit model).
bool is_explicit_transitions(const std::filesystem::path& path);
// Whether this build reads gzip-compressed files (any of the files ending in .gz; zlib).
bool explicit_gzip_supported();

// Sets factor k's persistence to persistence[k] (one value per factor, each >= 1) and
// rebuilds the schedule; throws std::invalid_argument naming the problem otherwise.
void set_persistence(Model& model, std::span<const std::uint32_t> persistence);

}  // namespace apsolve
