// The naive approaches of Section 3, as baselines for AP-PI (docs/algorithms.md, "Baselines"):
//   exhaustive         macro-actions = open-loop c-persistent action sequences over a period,
//                      solved as a standard MDP with discount gamma^L;
//   augmented          state (phase, s, previous action), reachable part, standard PI
//                      (Theorem 3: same optimum as AP-PI);
//   augmented-history  state (phase, s, the last L actions), standard PI (exponential in L);
//   naive              the optimal policy of the model without persistence, executed under it;
//   stationary         the best stationary deterministic policy executed under persistence.
// Every call takes one options struct and returns one result value; nothing is global.
// Each objective is the exact value, in the original persistent model, of what the method
// produces. Methods that can explode compute their size first and throw ResourceError
// (naming states, actions and bytes) before allocating anything large.
#pragma once
#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apsolve/model.hpp"
#include "apsolve/policy.hpp"

namespace apsolve {

// ---- Standard policy iteration over a general row-grouped MDP (on backup_row) -------------

struct StandardPiOptions {
  double tolerance = 1e-10;              // certified bound on max_s |V - V*|
  std::optional<std::uint64_t> max_iterations;  // improvements; unset: cycles_to_certify
  const std::atomic<bool>* stop = nullptr;
};

struct StandardPiResult {
  bool converged = false, interrupted = false;
  std::vector<double> values;          // V(s), one per group
  std::vector<std::uint32_t> choice;   // chosen row of each group, relative to group_start[s]
  double error_bound = 0.0;            // max_s |V - V*| <= ||T V - V|| / (1 - gamma)
  std::uint64_t iterations = 0, sweeps = 0;
};

// Groups of P are states, rows of a group are that state's actions; reward has one entry per
// row. Evaluation: Gauss-Seidel sweeps to a tolerance; improvement keeps ties.
StandardPiResult solve_standard_pi(const TransitionMatrix& P, const std::vector<double>& reward,
                                   double discount, const StandardPiOptions& options = {});

// ---- Baselines ------------------------------------------------------------------------------

struct BaselineOptions {
  double tolerance = 1e-9;
  std::optional<std::uint64_t> max_iterations;  // unset: each solver's default (default_caps)
  std::uint64_t budget = 0;  // bytes the built problem may hold; 0: default_memory_limit()
  // stationary: enumerate all |A|^|S| policies up to this many, else local search.
  std::uint64_t enumeration_limit = 4096;
  std::uint32_t restarts = 4;   // stationary local search: random restarts besides `naive`
  std::uint64_t seed = 1;
  unsigned threads = 0;  // for the exact evaluations in the persistent model; 0: OpenMP default
  const std::atomic<bool>* stop = nullptr;
};

// The size of the problem a method builds and solves (or would build).
struct BaselineSize {
  std::uint64_t states = 0, actions = 0, entries = 0;  // actions = (state, action) rows
  std::uint64_t bytes = 0;
};

struct BaselineResult {
  std::string method;
  bool converged = false;
  double objective = 0.0;       // exact value of the produced policy in the persistent model
  std::vector<double> values;   // V(s) at phase 0 in the persistent model
  double error_bound = 0.0;     // on the objective's computation (evaluation bound)
  PeriodicPolicy policy;        // closed-loop form (see policy_exact)
  bool policy_exact = true;     // false: `policy` only approximates the open-loop macro policy
  BaselineSize solved;
  std::uint64_t iterations = 0;
  double seconds = 0.0;
  nlohmann::json extra = nlohmann::json::object();  // method-specific, written to the solution
};

// Size estimates (upper bounds on entries) computed without building anything.
BaselineSize exhaustive_size(const Model& model);
BaselineSize augmented_size(const Model& model);          // full (phase, s, prev) space
BaselineSize augmented_history_size(const Model& model);  // full (phase, s, history) space
std::uint64_t macro_action_count(const Model& model);     // saturating prod_k n_k^(L/c_k)

BaselineResult solve_exhaustive(const Model& model, const BaselineOptions& options = {});
BaselineResult solve_augmented(const Model& model, const BaselineOptions& options = {});
BaselineResult solve_augmented_history(const Model& model, const BaselineOptions& options = {});
BaselineResult solve_naive(const Model& model, const BaselineOptions& options = {});
BaselineResult solve_stationary(const Model& model, const BaselineOptions& options = {});

// Names accepted by --method besides ap-pi/ap-vi, in the order --compare runs them.
const std::vector<std::string>& baseline_names();
BaselineResult solve_baseline(const std::string& name, const Model& model,
                              const BaselineOptions& options = {});

}  // namespace apsolve
