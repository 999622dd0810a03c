// The front door (docs/algorithms.md, "The front door"): a request says what to solve, one
// call admits the model, runs the method and returns what ap-solution/1 holds. The CLI,
// apsolve-mpi, the Python package, proofs-check and the fuzz seed maker are faces of it: none
// keeps defaults or admission checks of its own.
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "apsolve/baselines.hpp"
#include "apsolve/format.hpp"
#include "apsolve/model.hpp"
#include "apsolve/policy.hpp"
#include "apsolve/properties.hpp"
#include "apsolve/solvers.hpp"

namespace apsolve {

// A request that cannot run as asked (an unknown method or evaluation, an option the method
// does not use): the CLI's usage error, Python's ValueError. Exit status 2.
class RequestError : public std::invalid_argument {
public:
  using std::invalid_argument::invalid_argument;
};

// What to solve. Every default is the library's: an unset cap is derived from the tolerance
// and gamma^L (default_caps), an unset memory limit is default_memory_limit(), `automatic`
// evaluation is resolved by choose_evaluation.
struct Request {
  std::string method = "ap-pi";  // ap-pi, ap-vi, or one of baseline_names()
  Limits limits;                 // tolerance, caps, threads, memory limit, stop flag, progress
  Evaluation evaluation = Evaluation::automatic;  // AP-PI only
  double tie_tolerance = kDefaultTieTolerance;    // AP-PI only
  bool elimination = false;  // AP-PI only: action elimination in the improvement (docs/algorithms.md)
  // AP-PI: a random initial policy pi^0 (Algorithm 1); the stationary baseline: its search.
  std::optional<std::uint64_t> seed;
  // Baselines: bytes the problem a method builds may take (unset: the memory limit).
  std::optional<std::uint64_t> budget;
  // Set: this property (PRISM/Storm syntax, apsolve/properties.hpp) instead of the discounted
  // objective, over the same c-persistent policies; the limits apply, the AP-PI options do not.
  // method: ap-pi (check_property) or kPropertyBaseline (its product route, with the budget).
  std::optional<std::string> property;
  // With an R[C<=k] property only: its discount, terminal reward and per-step values
  // (pymdptoolbox's FiniteHorizon; apsolve/properties.hpp).
  HorizonOptions horizon;
  // With an R[LRA] property only: PropertyOptions::chain_bias (the policy's gain and bias).
  bool chain_bias = false;
};

const std::vector<std::string>& method_names();  // ap-pi, ap-vi, then the baselines
// The one baseline that answers a property (solve_augmented_property): a property request
// runs ap-pi (the AP route) or this (the product route); --compare runs both.
inline constexpr const char* kPropertyBaseline = "augmented";
bool is_baseline(const std::string& method);

// The solver options and baseline options a request runs with.
SolveOptions solve_options(const Request& request);
BaselineOptions baseline_options(const Request& request);

// Every refusal of a request before it runs, in the order the CLI reports them:
//   admit_request: the method exists and uses every option given (RequestError), a property
//     parses (PropertyError, an InputError naming its column);
//   admit_model: the model can be solved: its values max |R| / (1 - gamma) stay finite
//     (InputError naming `source`, the state and the action).
// solve() calls both; apsolve-mpi calls admit_model on each rank's rows.
void admit_request(const Request& request);
void admit_model(const Model& model, const std::string& source);

// What a solve produced: the ap-solution/1 document (values, policy, bound and the documented
// extras: status, evaluation, sweeps, tolerance, statistics, or the baseline's fields) and the
// figures a summary prints besides.
struct Answer {
  Solution solution;
  Outcome outcome;               // status, the certified bound, iterations, sweeps, seconds
  EvaluationChoice evaluation;   // AP-PI: the evaluation it ran and why
  bool evaluates = false;        // AP-PI: `evaluation` applies (AP-VI and baselines have none)
  double evaluation_seconds = 0.0, improvement_seconds = 0.0;
  std::vector<IterationRecord> history;
  WorkCounts work;
  BaselineSize solved;           // baselines: the problem the method built
  bool policy_exact = true;      // baselines: false when the policy approximates the method's
  std::optional<PropertyResult> property;  // a property's enclosures per state and step policy
};

// Admits and runs `request` on `model`; `source` names the model in messages ("" : the model's
// name). An interrupted solve returns status `interrupted`.
Answer solve(const Model& model, const Request& request, const std::string& source = "");
// The Answer of an AP-PI or AP-VI result that an engine produced (apsolve-mpi runs its own).
Answer answer_from(const Model& model, SolveResult result, const Request& request);
// The ap-solution/1 of a property run: method "property", objective = result; extra holds
// "property", "result", "bounds" ([lo, hi], "inf" strings when infinite) and, for bounded
// properties, "step_policy" (docs/formats.md).
Solution property_solution(const Model& model, const PropertyResult& result);

// The exact value of a stored policy under the request's limits and evaluation (apsolve
// evaluate, Python's evaluate): solution.extra holds evaluation_error_bound; `method` is the
// stored policy's.
Answer evaluate(const Model& model, const PeriodicPolicy& policy, const Request& request,
                const std::string& method = "policy", const std::string& source = "");

// --compare: AP-PI and then every baseline under one request, whose budget (else memory
// limit) bounds them all; a baseline that would not fit is a row with `skipped` (the
// library's reason). `measure`, when set, is called before each method (true) and after it
// (false), returning the figure stored in peak_bytes (the CLI: peak resident memory).
// With a property, the rows are ap-pi and kPropertyBaseline (the AP and the product route);
// objective is the result, [lower, upper] its certified enclosure; every other baseline is a
// row with `skipped` (it answers the discounted objective only).
struct CompareRow {
  std::string method, skipped;
  double objective = 0.0, seconds = 0.0;
  double lower = 0.0, upper = 0.0;  // a property's enclosure (else the objective)
  std::uint64_t states = 0, actions = 0, entries = 0;  // the size of what the method solved
  std::uint64_t peak_bytes = 0;
  bool converged = false;
};
struct Comparison {
  std::vector<CompareRow> rows;  // rows[0] is AP-PI, the reference of every gap
  Solution reference;            // AP-PI's ap-solution/1 (for a report beside the rows)
  bool interrupted = false;      // the stop flag ended it; the rows so far
};
Comparison compare(const Model& model, const Request& request, const std::string& source = "",
                   const std::function<std::uint64_t(bool)>& measure = {});

}  // namespace apsolve
