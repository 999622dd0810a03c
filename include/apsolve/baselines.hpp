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
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apsolve/model.hpp"
#include "apsolve/policy.hpp"
#include "apsolve/properties.hpp"
#include "apsolve/solvers.hpp"

namespace apsolve {

// ---- Standard policy iteration over a general row-grouped MDP (on backup_row) -------------

// limits: tolerance bounds max_s |V - V*|; max_iterations caps the improvements (unset:
// cycles_to_certify), max_sweeps the Gauss-Seidel sweeps; progress is called once per
// improvement. The solver is serial and its problem is built: threads and memory_limit do not
// apply (they are there for the baselines, which pass their limits on whole).
struct StandardPiOptions {
  Limits limits = limits_with_tolerance(1e-10);
  // The rows that may be chosen, one bit per row (Model::available); null: every row. Every
  // group keeps at least one.
  const std::vector<bool>* available = nullptr;
};

struct StandardPiResult {
  Outcome outcome;                     // error_bound: max_s |V - V*| <= ||T V - V|| / (1 - gamma)
  std::vector<double> values;          // V(s), one per group
  std::vector<std::uint32_t> choice;   // chosen row of each group, relative to group_start[s]
};

// Groups of P are states, rows of a group are that state's actions; reward has one entry per
// row. Evaluation: Gauss-Seidel sweeps to a tolerance; improvement keeps ties.
StandardPiResult solve_standard_pi(const TransitionMatrix& P, const std::vector<double>& reward,
                                   double discount, const StandardPiOptions& options = {});

// ---- Baselines ------------------------------------------------------------------------------

// limits: handed on whole to standard PI and to the exact evaluation; memory_limit also bounds
// the problem a method builds (the CLI's --budget), threads the evaluations.
struct BaselineOptions {
  Limits limits = limits_with_tolerance(1e-9);
  // stationary: enumerate all |A|^|S| policies up to this many, else local search.
  std::uint64_t enumeration_limit = 4096;
  std::uint32_t restarts = 4;   // stationary local search: random restarts besides `naive`
  // stationary local search without --max-iterations or --max-sweeps: the transition entries
  // its evaluations may read in all (a few seconds of sweeps), after which it stops with
  // status sweep_limit and extra["search_cap"] says so; 0: no default cap.
  std::uint64_t search_entries = 1'000'000'000;
  std::uint64_t seed = 1;
};

// The size of the problem a method builds and solves (or would build).
struct BaselineSize {
  std::uint64_t states = 0, actions = 0, entries = 0;  // actions = (state, action) rows
  std::uint64_t bytes = 0;
};

struct BaselineResult {
  std::string method;
  // status: the solve's, then the exact evaluation's; error_bound: the evaluation's bound on
  // the objective; iterations: the solver's (stationary: evaluations); sweeps: both.
  Outcome outcome;
  double objective = 0.0;       // exact value of the produced policy in the persistent model
  std::vector<double> values;   // V(s) at phase 0 in the persistent model
  PeriodicPolicy policy;        // closed-loop form (see policy_exact)
  bool policy_exact = true;     // false: `policy` only approximates the open-loop macro policy
  BaselineSize solved;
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

// The product route of a property (--compare, --method augmented with --property): the
// augmented state (phase, s, previous action), reached from (0, s, 0) for every state s,
// solved by the property solvers as a standard MDP (check_property_on). Theorem 3 makes its
// optimum check_property's; `result.policy` maps each (t, s, x) from its first node.
struct AugmentedPropertyResult {
  PropertyResult result;
  BaselineSize solved;
};
BaselineSize augmented_property_size(const Model& model);
AugmentedPropertyResult solve_augmented_property(const Model& model, const Property& property,
                                                 const BaselineOptions& options = {});

// Names accepted by --method besides ap-pi/ap-vi, in the order --compare runs them.
const std::vector<std::string>& baseline_names();
BaselineResult solve_baseline(const std::string& name, const Model& model,
                              const BaselineOptions& options = {});

}  // namespace apsolve
