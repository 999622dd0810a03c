// Properties in PRISM/Storm syntax (contract, "Labels and properties"), optimised over
// c-persistent policies: phase 0 at step 0, the fixed factors keep the previous action's values.
// Solved on the explicit product MDP over nodes (phase t, state s, fixed part x of the previous
// action at t) — the phase tables' own layout (apsolve/table_layout.hpp), so a node's choice is a
// policy table entry (docs/algorithms.md, "Properties").
//
// Unbounded properties are certified: graph precomputation (probability 0 and 1), end
// components collapsed, then policy iteration whose bounds one sweep checks (P[F], P[U], R[F]),
// else interval iteration (probabilities, long-run averages) or optimistic value iteration
// (expected rewards); `lower` <= value <= `upper` for the optimum. Bounded ones
// (F<=k, U<=k, C<=k) are backward induction, exact up to rounding, one decision rule per step.
#pragma once
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/model.hpp"
#include "apsolve/policy.hpp"
#include "apsolve/simulation.hpp"
#include "apsolve/solvers.hpp"

namespace apsolve {

// The discounted objective's guard: InputError(file, "/discount", "... a discount is needed ...")
// for a model without discount (no `discount` key, or exactly 1). Every discounted entry point
// (the front door) calls it before solving.
void require_discount(const Model& model, const std::string& file);

// A bad property: an InputError with file "property" and pointer "column N" (1-based, the
// position in the property text), so the message reads "property: at column N: problem".
class PropertyError : public InputError {
public:
  PropertyError(std::size_t column, const std::string& problem);
  std::size_t column() const noexcept { return column_; }

private:
  std::size_t column_;
};

struct StateFormula {
  enum class Kind { constant, label, negation, conjunction, disjunction };
  Kind kind = Kind::constant;
  bool value = true;         // constant
  std::string label;         // label: the name without quotes
  std::size_t column = 1;    // where it starts in the text
  std::vector<StateFormula> operands;  // negation: 1, conjunction/disjunction: 2
};

enum class Measure { probability, reward };      // P, R
enum class Direction { max, min, unique };       // Pmax/Rmax, Pmin/Rmin, P/R (one choice per state)
enum class PathOperator { eventually, until, cumulative, long_run };  // F, U, C, LRA (also S)

struct Property {
  std::string text;
  Measure measure = Measure::probability;
  Direction direction = Direction::max;
  PathOperator path = PathOperator::eventually;
  std::optional<std::uint64_t> step_bound;  // F<=k, U<=k, C<=k (C always has one)
  StateFormula hold;  // U's left operand; `true` for F
  StateFormula goal;  // F's and U's target
  std::size_t direction_column = 1;  // where "P"/"R" starts (for "asks for min or max")
  bool bounded() const { return step_bound.has_value(); }
};

// Syntax (spacing free):  ("P" | "Pmax" | "Pmin") "=?" "[" path "]"  with path
//   F [<=k] phi  |  phi U [<=k] phi ;  ("R" | "Rmax" | "Rmin") "=?" "[" (F phi | C<=k | LRA | S) "]".
// phi: "label" | true | false | !phi | phi & phi | phi | phi | ( phi ); ! binds tightest, then &,
// then |. k: a non-negative decimal integer. Throws PropertyError at the offending column.
Property parse_property(const std::string& text);

// One byte per state: 1 where s satisfies f. Labels are the model's, plus "init" (positive
// initial probability) and "deadlock" (absorbing: every joint action returns to s with
// probability 1) unless the model defines them. PropertyError at the label for an unknown one.
std::vector<char> satisfying_states(const Model& model, const StateFormula& f);

// R[C<=k] as pymdptoolbox's FiniteHorizon poses it (backward induction, docs/algorithms.md):
// the reward of step i weighted by discount^i, terminal(s) collected after step k (weight
// discount^k; empty: 0), and with keep_values the value table of every step. The defaults are
// PRISM's C<=k. Only a C<=k property takes other values (std::invalid_argument otherwise).
struct HorizonOptions {
  double discount = 1.0;          // in (0, 1]
  std::vector<double> terminal;   // empty or one finite value per state
  bool keep_values = false;
  bool is_default() const { return discount == 1.0 && terminal.empty() && !keep_values; }
};

struct PropertyOptions {
  // tolerance: the width the enclosure [lower, upper] of every phase-0 value must reach
  // (tolerance_kind relative: tolerance times the value's magnitude, Storm's --relative);
  // max_iterations caps the sweeps of each iterative phase (unset: 10^7); memory_limit bounds
  // the product; stop interrupts; threads split policy iteration's improvement steps (the
  // sweeps are serial). progress: after every sweep of the iterations (interval, optimistic,
  // relative value iteration), the enclosure's width as residual and bound.
  Limits limits = limits_with_tolerance(1e-6);
  HorizonOptions horizon;
  // R[LRA]: also the returned policy's chain (recurrent_classes, policy_gain, relative_values
  // below), one sparse LU solve over the whole product: off unless asked for (Python's check,
  // mdptoolbox's RelativeValueIteration), since the LU of a large chain is refused or slow.
  bool chain_bias = false;
};

struct PropertyResult {
  Property property;
  double result = 0.0;                 // sum_s initial(s) V(s); +infinity when infinite
  double lower = 0.0, upper = 0.0;     // certified enclosure of result
  std::vector<double> values;          // V(s) at phase 0, the middle of its enclosure
  std::vector<double> lower_values, upper_values;  // per state, at phase 0
  PeriodicPolicy policy;  // unbounded: the optimising L-periodic policy (greedy on the bounds)
  StepPolicy steps;       // bounded: one rule per step 0 .. k-1 (policy then holds steps 0 .. L-1)
  // horizon.keep_values: k + 1 tables, step_values[i][s * X_t + x] the value at step i (t = i mod
  // L, x the held values), step k's the terminal reward.
  std::vector<std::vector<double>> step_values;
  // R[LRA] with chain_bias (check_property's own product): the chain `policy` induces on the nodes (t, s, x), its
  // recurrent classes and, when it has one, its exact gain and relative values (bias) h solving
  // h + g = R_pi + P_pi h, normalised h = 0 at (phase 0, state 0), by one sparse LU solve:
  // relative_values[s] is h at phase 0. A multichain chain: policy_gain NaN, relative_values empty.
  std::uint32_t recurrent_classes = 0;
  double policy_gain = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> relative_values;
  // The stopping rule asked for (Limits::tolerance, read as tolerance_kind says, solvers.hpp).
  // status: converged when every phase-0 enclosure meets it; precision_limit when a target lies
  // below what a double-precision certificate reaches (docs/algorithms.md, "Stopping rule of
  // property solves"), the enclosure still certified; error_bound: max width over phase-0
  // values (0 for exact ones); iterations: sweeps; seconds: the whole check.
  double tolerance = 0.0;
  ToleranceKind tolerance_kind = ToleranceKind::absolute;
  Outcome outcome;
  std::uint64_t product_nodes = 0, product_rows = 0, product_entries = 0;  // what was solved
};

PropertyResult check_property(const Model& model, const Property& property,
                              const PropertyOptions& options = {});
PropertyResult check_property(const Model& model, const std::string& text,
                              const PropertyOptions& options = {});

// A standard MDP whose nodes stand for (phase, state, fixed part): check_property builds the
// product (one node per triple); the augmented baseline builds (phase, state, previous action),
// several nodes per triple, reached ones only (the product route of --compare). Nodes come in
// phase order; node v's rows are its candidates, candidates(model, t, state[v], fixed[v])
// in that order (model.hpp: the free parts f = 0 .. F_t - 1, joint action compose(t, fixed[v],
// f), without a mask); start[s] is state s's node at phase 0 (X_0 = 1).
struct PropertyMdp {
  TransitionMatrix transitions;
  std::vector<double> reward;                       // per row
  std::vector<std::uint32_t> phase, state, fixed;   // per node
  std::vector<std::uint64_t> start;                 // per model state
};
// check_property on `mdp` instead of the product it would build (same solvers, same result
// fields; a triple's decision rule is taken from its first node). std::invalid_argument for an
// mdp that breaks the layout above.
PropertyResult check_property_on(const Model& model, const Property& property, PropertyMdp mdp,
                                 const PropertyOptions& options = {});


// Monte Carlo estimate of `property` under a c-persistent policy, executed from phase 0 (App. D's
// execution; the held values need no random start since X_0 = 1). Bounded properties run their
// k steps with steps.actions[i] and the estimate is unbiased (bias 0). Unbounded ones run the
// periodic policy for options.horizon steps; an episode ends at the goal, or where the goal (P:
// through hold states) is out of reach under every action (value 0 there). The horizon's bias
// is one-sided and honest: P[F]: [0, fraction undecided]; R[F]: [0, inf) while some episode is
// undecided (or out of the goal's reach: its reward is infinite); LRA, the H-step average:
// unbounded (agreement needs the plain interval). `undecided` counts those episodes.
SimulationResult simulate_property(const Model& model, const Property& property, const PeriodicPolicy& policy,
                                   const StepPolicy& steps, const SimulationOptions& options);

// The verdict for an exact enclosure [lower, upper] (simulation_verdict on its middle and
// half-width). An infinite value agrees when some episode never reached the goal, and is
// inconclusive when every one did.
SimulationVerdict property_simulation_verdict(const SimulationResult& r, double lower, double upper);

}  // namespace apsolve
