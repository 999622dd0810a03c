// Explicit models of PRISM and Storm (contract, "Explicit models of PRISM and Storm";
// docs/formats.md): a transition file (.tra) and optional labels, state rewards, transition
// rewards and state names, or one Storm DRN file (.drn); each dialect detected from the content,
// each file optionally gzip-compressed (a name ending in .gz). The files are read line by line
// into the row-grouped CSR; no document is held.
#pragma once
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "apsolve/format.hpp"
#include "apsolve/model.hpp"
#include "apsolve/output_file.hpp"

namespace apsolve {

struct ExplicitFiles {
  std::filesystem::path transitions;                     // .tra (PRISM or Storm) or .drn
  std::filesystem::path labels, state_rewards, transition_rewards, states;  // empty: none; not with DRN
  std::string reward_model{};  // DRN: the reward model R comes from; empty: the only one (none: R = 0)
};

// The model: one action factor "action" whose values are the action labels where every choice
// has one and choice j carries the same label in every state, else the indices "0".."k-1";
// R(s,a) = state reward of s + expected transition reward of (s,a) (DRN: + the action reward);
// labels from the .lab file or the DRN state lines ("init" and "deadlock" included); initial distribution uniform over the "init" states (state 0
// without one); no discount. A state with another number of choices than state 0 is refused
// (state-dependent choices are not supported yet). Every malformed line throws
// InputError(file, "line N", problem).
Model load_explicit_model(const ExplicitFiles& files, const LoadOptions& options = {});

// True for a path ending in .tra, .drn, .tra.gz or .drn.gz (the CLI's test for an explicit model).
bool is_explicit_transitions(const std::filesystem::path& path);
// Whether this build reads gzip-compressed files (any of the files ending in .gz; zlib).
bool explicit_gzip_supported();

// Writing them (docs/formats.md, "Writing explicit models"): PRISM's files, Storm's dialect or
// one DRN file. The choices are the joint actions, named by their labels ("(1,on)"; with one
// factor its value names) where no
// label has a blank (PRISM's fifth column, DRN's action names; Storm's .tra has none), else by
// index; R(s,a) is written on every transition of (s,a) (.trew, .trans.rew) or as DRN's action
// reward; the labels with "init" first (the support of the initial distribution, which must be
// uniform on it; DRN loses a label no state carries); PRISM's .sta names the states where no name has a blank. Not written: the
// factors' structure and persistences, the discount. Reading the files back gives the same
// transitions, rewards, initial distribution, labels (plus "init") and, for PRISM, the state
// names, every double exactly. A negative reward or a non-uniform initial distribution is an
// InputError naming `path`. `chain`: a Markov chain (one joint action; PRISM's `states
// transitions`, Storm's `dtmc`, DRN's DTMC), its rewards as state rewards (.srew, .state.rew).
enum class ExplicitDialect { prism, storm, drn };
// .drn: DRN; .tra: PRISM's, or Storm's with `storm`; anything else is std::invalid_argument.
ExplicitDialect explicit_dialect_for(const std::filesystem::path& path, bool storm);
// The files write_explicit_model writes: the .tra (or .drn) first, then beside it .lab, the
// rewards' file where some reward is not 0 (.trew/.srew, .trans.rew/.state.rew) and PRISM's .sta.
std::vector<std::filesystem::path> explicit_output_files(const Model& model, const std::filesystem::path& path,
                                                         ExplicitDialect dialect, bool chain = false);
// `variables`: the .sta's first line between its parentheses (the names' tuple, e.g. "phase,state,held").
void write_explicit_model(const Model& model, const std::filesystem::path& path, ExplicitDialect dialect,
                          bool chain = false, const OutputOptions& options = {}, std::string_view variables = "state");

// Sets factor k's persistence to persistence[k] (one value per factor, each >= 1) and
// rebuilds the schedule; throws std::invalid_argument naming the problem otherwise.
void set_persistence(Model& model, std::span<const std::uint32_t> persistence);

}  // namespace apsolve
