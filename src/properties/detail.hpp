// Internal to src/properties: the explicit product MDP, its graph algorithms and the iteration
// over a quotient system. docs/algorithms.md, "Properties", maps each to its source.
#pragma once
#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <limits>
#include <span>
#include <vector>

#include "apsolve/model.hpp"
#include "apsolve/properties.hpp"
#include "apsolve/solvers.hpp"

namespace apsolve::property_detail {

inline constexpr std::uint32_t kNone = UINT32_MAX;

// Limits::progress after a sweep of a property's iteration (the CLI's --progress line), the
// enclosure's width (`width()`, computed only when a callback is set) as residual and bound.
template <class Width>
void report_sweep(const Limits& limits, const char* method, std::uint64_t sweeps,
                  std::chrono::steady_clock::time_point start, Width&& width) {
  if (!limits.progress) return;
  const double w = width();
  limits.progress({method, sweeps, sweeps, w, w,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 0});
}
using Mask = std::vector<char>;  // one byte per node (or row)

// Nodes (t, s, x) numbered offset[t] + s * X_t + x (the phase tables' layout); node group g of
// M holds a row per candidate a of (t, s, x) (`candidates`, model.hpp: compose(t, x, f) for
// every f without a mask), taking a to the successor nodes (t + 1 mod L, s', fixed_part(t + 1
// mod L, a)), so an unavailable pair is no row at all. Zero-probability entries are dropped.
// Any PropertyMdp becomes one (finish_product): nodes in phase order, offset[t] the first of
// phase t; the augmented baseline's nodes (t, s, prev) share (t, s, x) with each other.
// A rank's product (src/mpi) is built on its slice with columns = owned + ghost states: the
// nodes of states >= `states` are ghosts, without rows, whose values a Halo fills.
struct Product {
  std::uint32_t period = 1, states = 0;
  std::uint32_t columns = 0;           // states plus ghost states (no ghosts: = states)
  std::vector<std::uint64_t> offset;   // L + 1
  std::vector<std::uint32_t> state;    // per node
  std::vector<std::uint32_t> fixed;    // per node: its fixed part x at its phase
  std::vector<std::uint64_t> start;    // per state: its node at phase 0
  std::vector<std::uint32_t> row_node; // per row: its node
  std::vector<std::uint32_t> action;   // per row: its joint action
  TransitionMatrix M;
  std::vector<double> reward;          // per row: R(s, a)
  // Rows into each node, for the backward searches: pred_row[pred_start[v] ..).
  std::vector<std::uint64_t> pred_start;
  std::vector<std::uint64_t> pred_row;

  std::uint64_t nodes() const { return M.num_states(); }
  bool ghost(std::uint64_t node) const { return state[node] >= states; }
  std::uint64_t rows() const { return M.num_rows(); }
  std::uint32_t phase_of(std::uint64_t node) const;
};
// columns (0: the model's states): the successor states' range; columns > |S| adds the ghost
// nodes (columns - |S| states, their nodes laid out as the owned ones, phase by phase), so that
// phase t's nodes are a table of columns * X_t values with the ghost rows last, the layout of a
// rank's value table W_t (docs/mpi.md).
std::uint64_t product_bytes(const Model& model, std::uint32_t columns = 0);
Product build_product(const Model& model, const Limits& limits, std::uint32_t columns = 0);
// Checks the layout of `mdp` (properties.hpp) and adds the offsets and predecessor lists
// (threads: those that prefault their big arrays, big_memory.hpp). Nodes of states >= |S| (up
// to columns) are ghosts and have no rows.
Product finish_product(const Model& model, PropertyMdp mdp, unsigned threads, std::uint32_t columns = 0);

// Node masks lifted from state masks (ghost nodes: 0).
Mask lift(const Product& p, const std::vector<char>& state_mask);

// The values of other ranks' nodes: exchange(t, block) fills the ghost rows of phase t's block
// of a node vector (columns * X_t values) from their owners. The serial solvers pass none.
struct Halo {
  virtual ~Halo() = default;
  virtual void exchange(std::uint32_t t, std::span<double> block) const = 0;
};

// Everything about the input, before anything large is built (InputError / PropertyError).
void admit_property(const Model& model, const Property& prop, const HorizonOptions& horizon);
// The per-state fields of `res` (values the middle of [lo, hi]) and result, lower, upper (their
// sums weighted by the initial distribution; +inf when any is), the outcome's status (converged
// only when every width <= tolerance), error bound (the largest finite width) and sweeps.
// The stopping rule is limits' (tolerance and its kind, properties.hpp); res records it.
void summarise(const std::vector<double>& initial, const std::vector<double>& lo, const std::vector<double>& hi,
               Status status, std::uint64_t sweeps, const Limits& limits, PropertyResult& res);
// A row of node v none of whose successors is in `set` (kNoRow: none).
std::uint64_t row_avoiding(const Product& p, std::uint64_t v, const Mask& set);
// The L-periodic policy of one product row per node (kNoRow: pi^0's available entry); a
// triple's first node decides; ghost nodes decide nothing.
PeriodicPolicy policy_of(const Model& model, const Product& p, const std::vector<std::uint64_t>& choice);
// pi^0 made executable under the model's mask: the entries no node decides.
PeriodicPolicy available_initial_policy(const Model& model);

// Bounded properties: backward induction over the steps k-1 .. 0, phase i mod L at step i, on
// the owned nodes; with a halo, the ghost rows of step i + 1's phase are exchanged before step i.
struct Induction {
  std::vector<double> values;  // per node, at step 0 (phase-0 nodes meaningful)
  StepPolicy steps;
  std::vector<std::vector<double>> step_values;  // horizon.keep_values: steps 0 .. k
};
// The bytes of k decision rules over `states` states (one per step, phase i mod L).
std::uint64_t rule_bytes(const Schedule& sc, std::uint32_t states, std::uint64_t k);
Induction induction(const Model& model, const Product& p, const Property& prop, const Mask& goal,
                    const Mask& hold, bool maximise, const Limits& limits, const HorizonOptions& horizon,
                    const Halo* halo = nullptr);

// Backward searches from `target` through `allowed` nodes. exists: some row reaches the set
// with positive probability; forall: every row does. `row_ok` (empty: all) restricts the rows
// (exists only). `via` (if given) receives for each node added the row that added it.
Mask exists_reach(const Product& p, const Mask& target, const Mask& allowed,
                  const Mask& row_ok = {}, std::vector<std::uint64_t>* via = nullptr);
Mask forall_reach(const Product& p, const Mask& target, const Mask& allowed);
// Pmax(allowed U target) = 1: the nested fixed point nu U. mu R (Prob1E); `via` gets, for each
// node in the result outside target, a row that keeps in U and moves towards target. `rows`
// (empty: all) restricts the policies to those rows.
Mask prob1_exists(const Product& p, const Mask& target, const Mask& allowed,
                  std::vector<std::uint64_t>& via, const Mask& rows = {});

// Maximal end components inside `inside` using the rows in `row_ok` (empty: all): per node
// its component id or kNone. Iterated SCC decomposition (Boost.Graph strong_components).
std::vector<std::uint32_t> end_components(const Product& p, const Mask& inside, const Mask& row_ok,
                                          std::uint32_t& count);

// R[LRA]'s gains: relative value iteration on each maximal end component m of `ec` (M of them,
// check.cpp), over the rows that stay in it; ref[m] its reference node (h = 0 there; kNoRow:
// on another rank). Per component the bracket [lo, hi] of its optimal gain, per node the row
// the last sweep chose (stay_choice), the status and the sweeps summed over the components.
// The distributed difference (src/mpi): refresh fills the ghost nodes' h (every phase) before a
// sweep; agree takes, over the ranks, the min of lo, the max of hi and the sum of at_ref (the
// reference node's owner has its value, every other rank 0), per active component.
struct GainHalo {
  virtual ~GainHalo() = default;
  virtual void refresh(std::vector<double>& h) const = 0;
  virtual void agree(std::vector<double>& lo, std::vector<double>& hi, std::vector<double>& at_ref) const = 0;
  virtual bool stopped() const = 0;
};
struct Gains {
  std::vector<double> lo, hi;
  std::vector<std::uint64_t> stay_choice;
  Status status = Status::converged;
  std::uint64_t sweeps = 0;
};
Gains component_gains(const Product& p, const std::vector<std::uint32_t>& ec, std::uint32_t M,
                      const std::vector<std::uint64_t>& ref, bool maximise, const Limits& limits,
                      const GainHalo* halo = nullptr);

// The chain that one row per node induces (`choice`; kNoRow: the node's first row), bias.cpp:
// its recurrent classes (the end components of those rows) and, when there is exactly one, its
// gain g and relative values h, h + g = r + P h with h[ref] = 0, by one sparse LU solve
// (UMFPACK; ResourceError over memory_limit). Otherwise gain is NaN and h empty.
struct ChainBias {
  std::uint32_t recurrent_classes = 0;
  double gain = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> h;
};
ChainBias chain_bias(const Product& p, const std::vector<std::uint64_t>& choice, std::uint64_t ref,
                     std::uint64_t memory_limit);

// A quotient system: unknown classes, each with candidate rows; a row's value is
// constant + sum_j p_j x[class_j]. Nodes outside it have fixed values.
struct System {
  std::vector<std::uint32_t> class_of;     // per node: class, input or kNone (fixed)
  std::vector<double> fixed;               // per node: its value when fixed
  std::vector<std::uint64_t> class_start{0};  // candidate rows of class c
  std::vector<std::uint64_t> source_row;   // per candidate: the product row (kNoRow: a stay row)
  std::vector<double> constant_lo, constant_hi;
  std::vector<char> leaves;  // per candidate: a positive entry to a fixed node (a stay row: 1)
  std::vector<std::uint64_t> entry_start{0};
  std::vector<std::uint32_t> entry_class;
  std::vector<double> entry_p;
  // Distributed (src/mpi) only, 0 serially: `inputs` unknowns after the classes (other ranks'
  // nodes, x[classes() ..]) that a SweepHalo fills; the last `shared` classes are end
  // components several ranks hold, each rank sweeping its members' candidates, merged after.
  std::uint32_t inputs = 0, shared = 0;
  std::uint32_t classes() const { return static_cast<std::uint32_t>(class_start.size() - 1); }
};
inline constexpr std::uint64_t kNoRow = UINT64_MAX;

// Builds a system: `cls` per node (kNone: fixed at fixed[node]; >= classes: an input, read
// but not swept); a node's candidate rows are
// its rows with row_ok (empty: all) that do not stay in its class (all successors in it): such
// a row is an end component's, which the quotient replaces by the class itself. with_reward: the row's reward adds to its
// constant. `stay` (empty: none) gives class c a row without successors whose constant is
// [stay_lo[c], stay_hi[c]] (NaN: none), the long-run average's "remain in this component".
// threads (0: OpenMP's default) split its two passes over the classes.
System make_system(const Product& p, const std::vector<std::uint32_t>& cls, std::uint32_t classes,
                   const std::vector<double>& fixed, const Mask& row_ok, bool with_reward, unsigned threads,
                   const std::vector<double>& stay_lo = {}, const std::vector<double>& stay_hi = {});

struct Iteration {
  std::vector<double> lo, hi;     // per class
  std::vector<std::uint64_t> best;  // per class: the chosen candidate (index into source_row)
  Status status = Status::iteration_limit;
  std::uint64_t sweeps = 0;
  // Policy iteration only: some class's target width lies below its rounding floor (a lower
  // bound of (I - P_pi)^-1 u s, docs/algorithms.md): the stopping rule cannot be met in doubles.
  bool below_floor = false;
  // Policy iteration only: the expected steps to leave exceed what doubles resolve (2^48): no
  // certificate; the iteration answers its a-priori enclosure with precision_limit.
  bool undetermined = false;
};
// How far the enclosures miss the stopping rule: max over classes of (hi - lo) minus the width
// the rule allows (allowed_width); <= 0: met.
double rule_excess(const Limits& limits, const std::vector<double>& lo, const std::vector<double>& hi,
                   std::uint32_t classes);
// What a distributed iteration adds to the serial one (src/mpi; the serial solvers pass none):
// before the sweep reaches class segments[i], refresh(i, x) fills the inputs it reads (the
// ghost nodes of the phase after segment i's); after it, merge() combines the shared classes'
// per-rank values (max or min over the ranks that have candidates; 0 where none has) and
// returns their largest change; max() and stopped() are agreed over all ranks. holds_optimum
// tells, per shared class, whether this rank's value in `part` (+-inf: none) is the optimum
// over the ranks (the first such rank; none where no rank has a value).
struct SweepHalo {
  std::vector<std::uint32_t> segments;
  virtual ~SweepHalo() = default;
  virtual void refresh(std::size_t segment, std::vector<double>& x) const = 0;
  virtual double merge(const System& sys, bool maximise, std::vector<double>& part, std::vector<double>& x) const = 0;
  virtual std::vector<char> holds_optimum(bool maximise, const std::vector<double>& part) const = 0;
  virtual double max(double local) const = 0;
  virtual bool stopped() const = 0;
  // Policy iteration over the ranks (src/mpi/policy_iteration.cpp), collective; as the serial
  // policy_iteration below, false where it does not certify (none by default).
  virtual bool policy_iteration(const System&, bool /*maximise*/, double /*floor*/, const Limits&, Iteration&) const {
    return false;
  }
};

// One Gauss-Seidel sweep G of x over the system with the given constants; returns max |change|.
// best (if not null) receives each class's optimal candidate. With a halo, x also holds the
// inputs, and the shared classes are swept Jacobi-style (each rank's part, then merged).
double sweep(const System& sys, const std::vector<double>& constant, bool maximise, std::vector<double>& x,
             std::vector<std::uint64_t>* best, const SweepHalo* halo = nullptr);

// Policy iteration (policy_iteration.cpp) from a proper (attractor) policy, each policy solved
// by BiCGSTAB; on success `it` holds lo <= optimum <= hi, checked by G(lo) >= lo, G(hi) <= hi
// (lo no lower than `floor`), its best candidates and the sweeps spent. False: no certificate
// (LRA's stay rows, no proper policy, a solve that failed, a check that failed, the stop flag).
bool policy_iteration(const System& sys, bool maximise, double floor, const Limits& limits, Iteration& it);
// The rules one policy-iteration step follows, serially and over the ranks (src/mpi):
// a candidate's value c_r + sum_j p_j x_j; the gain a row needs over the current one to replace
// it (loose while the solves are inexact, tight after the final one); the solves' tolerance
// (1e-2, tenfold tighter per step, down to 1e-9, then 1e-14); the certificate's d from the
// largest residual and |x| (rounding included).
double row_value(const System& sys, std::uint64_t r, const std::vector<double>& x);
double margin_of(double keep, bool tight);
double solve_tolerance(std::uint64_t improvements, bool tight);
inline double certificate_d(double residual, double max_abs) { return 2.0 * residual + 1e-15 * max_abs + 1e-300; }
// Policy iteration's certificate: lo = max(floor, x - d w), hi = x + d w (w at least 1; a
// relative 1e-12 for the checking sweep's rounding), kept in `it` (lo, hi, best) where one sweep
// G gives G(lo) >= lo and G(hi) <= hi on every class. x and w: per class (with a halo also the
// inputs, which the halo's sweep refreshes; x, w and d the same on every rank where they meet),
// the check and w's finiteness agreed over the ranks.
bool certify_enclosure(const System& sys, bool maximise, double floor, std::span<const double> x,
                       std::span<const double> w, double d, Iteration& it, const SweepHalo* halo = nullptr);

// Interval iteration (Gauss-Seidel) of x = opt_rows(constant + P x), lo from lo0. hi from hi0
// when `hi0_sound` (an a-priori upper bound), else (expected rewards) from the sound bound of
// k-step reward and stay probability once the lower iterates settle (iteration.cpp). Stops when
// every class meets the stopping rule (converged); precision_limit where policy iteration's
// certificate finds a target below its rounding floor, or where a sweep changes neither lo nor
// hi (an exact fixed point in doubles: more sweeps repeat it) before the rule is met, and with
// [lo0, hi0] ([lo0, inf) without hi0_sound) where policy iteration finds the value undetermined.
// With a halo (distributed): the halo's policy iteration (KSP solves) instead of the serial one;
// the rewards' upper bound is taken over all ranks, as are widths, changes and the stop flag.
Iteration iterate(const System& sys, bool maximise, double lo0, double hi0, bool hi0_sound,
                  const Limits& limits, const SweepHalo* halo = nullptr);

// The policy inside collapsed end components: from the nodes already `placed` (the exits,
// queued in `queue`), a backward search over rows that stay in the node's class gives every
// other member of the class a row towards its exit (choice[node]).
void walk_to_exits(const Product& p, const std::vector<std::uint32_t>& class_of, Mask& placed,
                   std::deque<std::uint64_t>& queue, std::vector<std::uint64_t>& choice);
// The predecessor lists of p's rows (pred_start, pred_row), from its matrix and row_node.
void add_predecessors(Product& p, unsigned threads);

}  // namespace apsolve::property_detail
