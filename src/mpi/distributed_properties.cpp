// Property checking over MPI (docs/mpi.md, "Properties"): each rank builds the library's product
// over (phase, state, held values) for its own states, with its ghost states as row-less ghost
// nodes. Bounded properties: the library's backward induction on it, the ghost rows of each
// step's values through the phase tables' VecScatter, one exchange per step. Pmin and Pmax of
// F and U, Rmin and Rmax of F: the probability-0/1 sets as distributed fixpoints, for Pmax (and
// Rmin's zero-reward ones) the end components of the undecided part (gathered, components.cpp),
// then the library's iteration with a halo: policy iteration over the ranks first
// (policy_iteration.cpp, KSP solves, the serial certificate), interval iteration where it does
// not certify. LRA: the end components of the whole
// product's graph (gathered on rank 0), their gains by distributed relative value iteration,
// then the same interval iteration with a stay row per component. Rank 0 gathers the values and the policy and sums the result as check_property does.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <optional>
#include <span>
#include <string>

#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/mpi/distributed.hpp"
#include "components.hpp"
#include "policy_iteration.hpp"
#include "properties/detail.hpp"

namespace apsolve::mpi {

using namespace property_detail;

namespace {

// A rank's ghost rows of a node vector are the ghost rows of its value tables. The stop flag
// is OR-reduced before each exchange, so that every rank stops at the same step.
struct TableHalo final : Halo {
  const DistributedOperators& ops;
  const std::atomic<bool>* stop;
  TableHalo(const DistributedOperators& o, const std::atomic<bool>* s) : ops(o), stop(s) {}
  void exchange(std::uint32_t t, std::span<double> block) const override {
    if (ops.any(stop && stop->load())) throw Interrupted();
    ops.exchange(t, block);
  }
};

// Runs `build` on every rank; a failure on any (bad input, over the memory limit) is agreed on
// before anything collective follows, so that no rank waits on one that has thrown.
template <class F>
void agreed(const DistributedOperators& ops, F&& build) {
  std::optional<Failure> failure;
  try {
    build();
  } catch (const InputError& e) {
    failure = Failure{2, e.what()};
  } catch (const ResourceError& e) {
    failure = Failure{2, e.what()};
  }
  if (auto code = agree_on_failure(ops.comm(), failure)) throw ReportedFailure(*code);
}

std::span<double> block(const Product& p, std::vector<double>& v, std::uint32_t t) {
  return {v.data() + p.offset[t], p.offset[t + 1] - p.offset[t]};
}

// The graph fixpoints of src/properties/product.cpp in sweep form: each pass reads the ghost
// nodes' flags (exchanged as 0/1 values, every phase) and sweeps the rank's rows; the passes
// stop when no rank changed a flag. No rank holds more than its own rows.
class Fixpoints {
public:
  Fixpoints(const DistributedOperators& ops, const Product& p, const std::atomic<bool>* stop)
      : ops_(ops), p_(p), stop_(stop) {}

  void exchange(std::vector<double>& v) const {
    if (ops_.any(stop_ && stop_->load())) throw Interrupted();  // every rank stops at the same pass
    for (std::uint32_t t = 0; t < p_.period; ++t) ops_.exchange(t, block(p_, v, t));
  }

  // The nodes that reach `target` through `allowed` ones with positive probability, by some
  // row (every = false: exists_reach, rows restricted to row_ok unless empty, `via` the row
  // that added a node, one towards the target) or by every row (forall_reach). Ghosts valid.
  Mask reach(const Mask& target, const Mask& allowed, bool every, const Mask& row_ok = {},
             std::vector<std::uint64_t>* via = nullptr) const {
    const auto& gs = p_.M.group_start();
    const auto& rs = p_.M.row_start();
    const auto& col = p_.M.column();
    std::vector<double> in(p_.nodes(), 0.0);
    for (std::uint64_t v = 0; v < p_.nodes(); ++v) in[v] = !p_.ghost(v) && target[v];
    for (bool changed = true; changed;) {
      exchange(in);
      bool mine = false;
      for (std::uint64_t v = 0; v < p_.nodes(); ++v) {
        if (p_.ghost(v) || in[v] != 0.0 || !allowed[v] || gs[v] == gs[v + 1]) continue;
        bool hit = every;
        std::uint64_t by = kNoRow;
        for (std::uint64_t r = gs[v]; r < gs[v + 1]; ++r) {
          if (!every && !row_ok.empty() && !row_ok[r]) continue;
          bool row_hits = false;
          for (std::uint64_t j = rs[r]; j < rs[r + 1] && !row_hits; ++j) row_hits = in[col[j]] != 0.0;
          if (row_hits != every) {
            hit = row_hits, by = r;
            break;
          }
        }
        if (hit) {
          in[v] = 1.0, mine = true;
          if (via) (*via)[v] = by;
        }
      }
      changed = ops_.any(mine);
    }
    Mask out(p_.nodes());
    for (std::uint64_t v = 0; v < p_.nodes(); ++v) out[v] = in[v] != 0.0;
    return out;
  }

  // prob1_exists (product.cpp) with these sweeps: U = reach(target); repeat with only the rows
  // that stay in U until U holds, a global decision.
  Mask prob1_exists(const Mask& target, const Mask& allowed, std::vector<std::uint64_t>& via) const {
    const auto& rs = p_.M.row_start();
    const auto& col = p_.M.column();
    Mask U = reach(target, allowed, false);
    Mask row_ok(p_.rows()), allowed_u(p_.nodes());
    for (;;) {
      for (std::uint64_t r = 0; r < p_.rows(); ++r) {
        bool ok = true;
        for (std::uint64_t j = rs[r]; j < rs[r + 1] && ok; ++j) ok = U[col[j]];
        row_ok[r] = ok;
      }
      for (std::uint64_t v = 0; v < p_.nodes(); ++v) allowed_u[v] = allowed[v] && U[v];
      Mask R = reach(target, allowed_u, false, row_ok, &via);
      if (!ops_.any(R != U)) return U;
      U = std::move(R);
    }
  }

private:
  const DistributedOperators& ops_;
  const Product& p_;
  const std::atomic<bool>* stop_;
};

// The distributed difference of the library's interval iteration (property_detail::iterate):
// classes are numbered phase by phase, L-1 .. 0, so that before the segment of phase t the
// values of phase t + 1's ghost nodes (the inputs) come from their owners through the phase
// tables' VecScatter; the end components (shared classes, one per component on every rank)
// are merged by one reduction a sweep.
class ReachHalo final : public SweepHalo {
public:
  ReachHalo(const DistributedOperators& ops, const Product& p, const System& sys, const std::atomic<bool>* stop)
      : ops_(ops), p_(p), sys_(sys), stop_(stop), buffer_(p.nodes(), 0.0) {}

  void refresh(std::size_t segment, std::vector<double>& x) const override {
    const std::uint32_t t = p_.period - 1 - static_cast<std::uint32_t>(segment), u = (t + 1) % p_.period;
    const std::uint32_t C = sys_.classes();
    for (std::uint64_t v = p_.offset[u]; v < p_.offset[u + 1]; ++v) {
      if (p_.ghost(v)) continue;
      const std::uint32_t c = sys_.class_of[v];
      buffer_[v] = c == kNone ? sys_.fixed[v] : x[c];
    }
    ops_.exchange(u, block(p_, buffer_, u));
    for (std::uint64_t v = p_.offset[u]; v < p_.offset[u + 1]; ++v) {
      const std::uint32_t c = sys_.class_of[v];
      if (p_.ghost(v) && c != kNone && c >= C) x[c] = buffer_[v];
    }
  }

  double merge(const System& sys, bool maximise, std::vector<double>& part, std::vector<double>& x) const override {
    if (part.empty()) return 0.0;
    MPI_Allreduce(MPI_IN_PLACE, part.data(), static_cast<int>(part.size()), MPI_DOUBLE, maximise ? MPI_MAX : MPI_MIN,
                  ops_.comm());
    const std::uint32_t own = sys.classes() - sys.shared;
    double change = 0.0;
    for (std::uint32_t m = 0; m < sys.shared; ++m) {
      const double v = std::isinf(part[m]) && (part[m] < 0) == maximise ? 0.0 : part[m];  // no candidate anywhere
      change = std::max(change, std::abs(v - x[own + m]));
      x[own + m] = v;
    }
    return change;
  }

  std::vector<char> holds_optimum(bool maximise, const std::vector<double>& part) const override {
    struct Located {
      double value;
      int rank;
    };
    std::vector<Located> at(part.size());
    for (std::size_t m = 0; m < part.size(); ++m) at[m] = {part[m], ops_.rank()};
    MPI_Allreduce(MPI_IN_PLACE, at.data(), static_cast<int>(at.size()), MPI_DOUBLE_INT, maximise ? MPI_MAXLOC : MPI_MINLOC,
                  ops_.comm());  // the lowest rank among equals
    std::vector<char> holds(part.size());
    for (std::size_t m = 0; m < part.size(); ++m) holds[m] = at[m].rank == ops_.rank() && std::isfinite(part[m]);
    return holds;
  }
  double max(double local) const override { return ops_.max(local); }
  bool stopped() const override { return ops_.any(stop_ && stop_->load()); }
  bool policy_iteration(const System& sys, bool maximise, double floor, const Limits& limits,
                        Iteration& it) const override {
    return distributed_policy_iteration(ops_, sys, *this, maximise, floor, limits, it);
  }

private:
  const DistributedOperators& ops_;
  const Product& p_;
  const System& sys_;
  const std::atomic<bool>* stop_;
  mutable std::vector<double> buffer_;
};

struct Enclosure {
  std::vector<double> lo, hi;
  std::vector<std::uint64_t> choice;
  Status status = Status::iteration_limit;
  std::uint64_t sweeps = 0;
};

// The undecided nodes' system and its interval iteration, for P[U] and R[F]: classes are the
// owned `unknown` nodes outside components, phase by phase from L - 1; the components (shared
// classes); then the inputs, the ghost nodes outside components. The library's iteration from
// 0 with a ReachHalo (an a-priori upper bound hi0 where hi0_sound). The policy (beside the rows
// already in e.choice): the classes' best candidates, and inside a component a walk to the exit
// with the best lower value over all ranks.
// LRA (`gains`): every node unknown, each component with its "stay" row of the gains' bracket
// (on every rank: a shared class's merge is a max or min, so a repeated row changes nothing),
// from [lo0, hi0]; a component whose best candidate is the stay row stays on gains->stay_choice.
void solve_unknown(const DistributedOperators& ops, const Product& p, const Mask& unknown,
                   const std::vector<double>& fixed, const Mask& row_ok, bool with_reward,
                   const GatheredComponents& ec, bool maximise, double lo0, double hi0, bool hi0_sound,
                   const Limits& limits, Enclosure& e, const Gains* gains = nullptr) {
  const std::uint64_t N = p.nodes();
  std::vector<std::uint32_t> cls(N, kNone);
  std::vector<std::uint32_t> segments;
  std::uint32_t C = 0;
  auto component = [&](std::uint64_t v) { return ec.of_node.empty() ? kNone : ec.of_node[v]; };
  for (std::uint32_t t = p.period; t-- > 0;) {
    segments.push_back(C);
    for (std::uint64_t v = p.offset[t]; v < p.offset[t + 1]; ++v)
      if (!p.ghost(v) && unknown[v] && component(v) == kNone) cls[v] = C++;
  }
  const std::uint32_t own = C;
  C += ec.count;
  std::uint32_t inputs = 0;
  for (std::uint64_t v = 0; v < N; ++v) {
    if (!unknown[v]) continue;
    if (component(v) != kNone) cls[v] = own + component(v);
    else if (p.ghost(v)) cls[v] = C + inputs++;
  }
  std::vector<double> stay_lo, stay_hi;
  if (gains) {
    stay_lo.assign(C, std::nan("")), stay_hi.assign(C, std::nan(""));
    for (std::uint32_t m = 0; m < ec.count; ++m) stay_lo[own + m] = gains->lo[m], stay_hi[own + m] = gains->hi[m];
  }
  System sys = make_system(p, cls, C, fixed, row_ok, with_reward, limits.threads, stay_lo, stay_hi);
  sys.inputs = inputs, sys.shared = ec.count;
  ReachHalo halo(ops, p, sys, limits.stop);
  halo.segments = std::move(segments);
  const Iteration it = iterate(sys, maximise, lo0, hi0, hi0_sound, limits, &halo);
  if (it.status == Status::interrupted) throw Interrupted();
  e.status = it.status, e.sweeps = it.sweeps;
  e.lo.assign(N, 0.0), e.hi.assign(N, 0.0);
  for (std::uint64_t v = 0; v < N; ++v) {
    if (p.ghost(v)) continue;
    const std::uint32_t c = cls[v];
    e.lo[v] = c == kNone ? fixed[v] : it.lo[c], e.hi[v] = c == kNone ? fixed[v] : it.hi[c];
    if (c == kNone || c >= own || sys.class_start[c] == sys.class_start[c + 1]) continue;
    // Not a row of v where the iteration stopped before its first sweep (LRA: all gains within
    // the tolerance already); check.cpp's `take` skips it likewise.
    if (const std::uint64_t r = sys.source_row[it.best[c]]; r != kNoRow && p.row_node[r] == v) e.choice[v] = r;
  }
  if (ec.count == 0) return;
  // Each component's exit: its best candidate by the lower values over all ranks (the lowest
  // node id among equals), set by its owner; the other members walk to it.
  const double worst = maximise ? -HUGE_VAL : HUGE_VAL;
  std::vector<double> best(ec.count, worst);
  std::vector<std::uint64_t> arg(ec.count, kNoRow), exit(ec.count, UINT64_MAX);
  for (std::uint32_t m = 0; m < ec.count; ++m)
    for (std::uint64_t r = sys.class_start[own + m]; r < sys.class_start[own + m + 1]; ++r) {
      double q = sys.constant_lo[r];
      for (std::uint64_t j = sys.entry_start[r]; j < sys.entry_start[r + 1]; ++j) q += sys.entry_p[j] * it.lo[sys.entry_class[j]];
      if (maximise ? q > best[m] : q < best[m]) best[m] = q, arg[m] = sys.source_row[r];
    }
  std::vector<double> top = best;
  MPI_Allreduce(MPI_IN_PLACE, top.data(), static_cast<int>(ec.count), MPI_DOUBLE, maximise ? MPI_MAX : MPI_MIN,
                ops.comm());
  const std::vector<std::uint64_t> gid = global_nodes(ops, p);
  for (std::uint32_t m = 0; m < ec.count; ++m)
    if (arg[m] != kNoRow && best[m] == top[m]) exit[m] = gid[p.row_node[arg[m]]];
  MPI_Allreduce(MPI_IN_PLACE, exit.data(), static_cast<int>(ec.count), MPI_UINT64_T, MPI_MIN, ops.comm());
  for (std::uint32_t m = 0; m < ec.count; ++m)
    if (arg[m] != kNoRow && exit[m] == gid[p.row_node[arg[m]]]) e.choice[p.row_node[arg[m]]] = arg[m];
  walk_in_components(ops, ec, exit, e.choice);
  if (!gains) return;
  for (std::uint64_t v = 0; v < N; ++v)  // no exit anywhere: the stay row was best
    if (!p.ghost(v) && component(v) != kNone && exit[component(v)] == UINT64_MAX) e.choice[v] = gains->stay_choice[v];
}

// P[hold U goal] as check.cpp's `reach` poses it: the probability-0/1 sets (distributed
// fixpoints; their ghost entries valid), for max the end components of the undecided nodes
// (gathered, components.cpp), then solve_unknown from [0, 1]. The policy on the fixed nodes:
// check.cpp's rows.
Enclosure unbounded_reach(const DistributedOperators& ops, const Product& p, const Mask& goal, Mask hold,
                          bool maximise, const Limits& limits) {
  const std::uint64_t N = p.nodes();
  for (std::uint64_t v = 0; v < N; ++v) hold[v] = hold[v] && !goal[v];
  const Fixpoints fix(ops, p, limits.stop);
  Enclosure e;
  e.choice.assign(N, kNoRow);
  std::vector<double> fixed(N, 0.0);
  Mask unknown(N, 0);
  if (maximise) {
    const Mask can = fix.reach(goal, hold, false);
    std::vector<std::uint64_t> via(N, kNoRow);
    const Mask one = fix.prob1_exists(goal, hold, via);
    for (std::uint64_t v = 0; v < N; ++v) {
      fixed[v] = one[v] ? 1.0 : 0.0;
      unknown[v] = can[v] && !one[v];
      if (!p.ghost(v) && one[v] && !goal[v]) e.choice[v] = via[v];
    }
  } else {
    const Mask positive = fix.reach(goal, hold, true);
    Mask zero(N);
    for (std::uint64_t v = 0; v < N; ++v) zero[v] = !positive[v];
    const Mask fails = fix.reach(zero, hold, false);
    for (std::uint64_t v = 0; v < N; ++v) {
      fixed[v] = fails[v] ? 0.0 : 1.0;
      unknown[v] = positive[v] && fails[v];
      if (!p.ghost(v) && zero[v] && hold[v]) e.choice[v] = row_avoiding(p, v, positive);
    }
  }
  GatheredComponents ec;  // Pmin needs none: a policy staying in one never reaches the goal
  if (maximise) {
    const std::uint64_t held = product_bytes(ops.slice().local, ops.slice().columns());
    ec = gather_end_components(ops, p, unknown, held, limits.memory_bytes());
  }
  solve_unknown(ops, p, unknown, fixed, {}, false, ec, maximise, 0.0, 1.0, true, limits, e);
  return e;
}

// R[F goal] as check.cpp's `reach_reward` poses it: infinite where the goal is not reached
// almost surely (Rmax: Pmin < 1, Rmin: Pmax < 1, distributed fixpoints); for Rmin only the rows
// that keep Pmax = 1, and its zero-reward end components collapsed (gathered: only the nodes
// with a zero-reward row inside travel); then solve_unknown with the rewards' sound upper bound.
Enclosure reach_reward(const DistributedOperators& ops, const Product& p, const Mask& own_goal, bool maximise,
                       const Limits& limits) {
  const std::uint64_t N = p.nodes();
  const auto& rs = p.M.row_start();
  const auto& col = p.M.column();
  const Fixpoints fix(ops, p, limits.stop);
  const Mask none(N, 0);
  const Mask goal = fix.reach(own_goal, none, false);  // the ghosts' flags from their owners
  Mask hold(N), finite(N), unknown(N), row_ok;
  for (std::uint64_t v = 0; v < N; ++v) hold[v] = !goal[v];
  Enclosure e;
  e.choice.assign(N, kNoRow);
  std::vector<std::uint64_t> via(N, kNoRow);
  if (maximise) {  // finite iff Pmin(F goal) = 1; no end component outside the goal there
    const Mask positive = fix.reach(goal, hold, true);
    Mask zero(N);
    for (std::uint64_t v = 0; v < N; ++v) zero[v] = !positive[v];
    const Mask fails = fix.reach(zero, hold, false, {}, &via);
    for (std::uint64_t v = 0; v < N; ++v) {
      finite[v] = !fails[v];
      if (p.ghost(v) || !hold[v]) continue;
      if (zero[v]) e.choice[v] = row_avoiding(p, v, positive);
      else if (fails[v]) e.choice[v] = via[v];  // towards the avoiding nodes
    }
  } else {
    finite = fix.prob1_exists(goal, hold, via);
    row_ok.assign(p.rows(), 0);
  }
  for (std::uint64_t v = 0; v < N; ++v) unknown[v] = finite[v] && !goal[v];
  GatheredComponents ec;
  if (!maximise) {
    Mask zero_row(p.rows(), 0), has_zero(N, 0);
    for (std::uint64_t r = 0; r < p.rows(); ++r) {
      bool ok = true, in = true;
      for (std::uint64_t j = rs[r]; j < rs[r + 1] && ok; ++j) ok = finite[col[j]], in = in && unknown[col[j]];
      row_ok[r] = ok;
      zero_row[r] = ok && p.reward[r] == 0.0;
      if (zero_row[r] && in && unknown[p.row_node[r]]) has_zero[p.row_node[r]] = 1;
    }
    const std::uint64_t held = product_bytes(ops.slice().local, ops.slice().columns());
    ec = gather_end_components(ops, p, fix.reach(has_zero, none, false), held, limits.memory_bytes(), zero_row);
  }
  std::vector<double> fixed(N);
  for (std::uint64_t v = 0; v < N; ++v) fixed[v] = finite[v] ? 0.0 : HUGE_VAL;
  solve_unknown(ops, p, unknown, fixed, row_ok, true, ec, maximise, 0.0, 0.0, false, limits, e);
  return e;
}

// component_gains' distributed difference: h's ghost nodes through the phase tables' exchange
// (every phase), the brackets and reference values by three reductions per sweep, the stop
// flag OR-reduced.
class GainExchange final : public GainHalo {
public:
  GainExchange(const DistributedOperators& ops, const Product& p, const std::atomic<bool>* stop)
      : ops_(ops), p_(p), stop_(stop) {}
  void refresh(std::vector<double>& h) const override {
    for (std::uint32_t t = 0; t < p_.period; ++t) ops_.exchange(t, block(p_, h, t));
  }
  void agree(std::vector<double>& lo, std::vector<double>& hi, std::vector<double>& at_ref) const override {
    const int n = static_cast<int>(lo.size());
    MPI_Allreduce(MPI_IN_PLACE, lo.data(), n, MPI_DOUBLE, MPI_MIN, ops_.comm());
    MPI_Allreduce(MPI_IN_PLACE, hi.data(), n, MPI_DOUBLE, MPI_MAX, ops_.comm());
    MPI_Allreduce(MPI_IN_PLACE, at_ref.data(), n, MPI_DOUBLE, MPI_SUM, ops_.comm());  // one nonzero term
  }
  bool stopped() const override { return ops_.any(stop_ && stop_->load()); }

private:
  const DistributedOperators& ops_;
  const Product& p_;
  const std::atomic<bool>* stop_;
};

// R[LRA] as check.cpp's `long_run` poses it: the maximal end components of the whole product
// (its graph gathered on rank 0, over the memory limit: exit 2), each component's gain by the
// library's relative value iteration with a GainExchange (distributed: a component may be the
// whole product), then solve_unknown on every node with a stay row per component.
Enclosure long_run(const DistributedOperators& ops, const Product& p, bool maximise, const Limits& limits) {
  const std::uint64_t N = p.nodes();
  const std::uint64_t held = product_bytes(ops.slice().local, ops.slice().columns());
  const GatheredComponents ec =
      gather_end_components(ops, p, Mask(N, 1), held, limits.memory_bytes(), {}, GatherAt::root);
  // Each component's reference node: its lowest global node, the serial first member.
  const std::vector<std::uint64_t> gid = global_nodes(ops, p);
  std::vector<std::uint64_t> lowest(ec.count, UINT64_MAX), ref(ec.count, kNoRow);
  for (std::uint64_t v = 0; v < N; ++v)
    if (!p.ghost(v) && ec.of_node[v] != kNone) lowest[ec.of_node[v]] = std::min(lowest[ec.of_node[v]], gid[v]);
  MPI_Allreduce(MPI_IN_PLACE, lowest.data(), static_cast<int>(ec.count), MPI_UINT64_T, MPI_MIN, ops.comm());
  for (std::uint64_t v = 0; v < N; ++v)
    if (!p.ghost(v) && ec.of_node[v] != kNone && gid[v] == lowest[ec.of_node[v]]) ref[ec.of_node[v]] = v;
  const GainExchange exchange(ops, p, limits.stop);
  const Gains gains = component_gains(p, ec.of_node, ec.count, ref, maximise, limits, &exchange);
  if (gains.status == Status::interrupted) throw Interrupted();
  double lo0 = HUGE_VAL, hi0 = -HUGE_VAL;
  for (std::uint32_t m = 0; m < ec.count; ++m) lo0 = std::min(lo0, gains.lo[m]), hi0 = std::max(hi0, gains.hi[m]);
  Enclosure e;
  e.choice.assign(N, kNoRow);
  solve_unknown(ops, p, Mask(N, 1), std::vector<double>(N, 0.0), {}, false, ec, maximise, lo0, hi0, true, limits, e,
                &gains);
  if (gains.status != Status::converged) e.status = gains.status;
  e.sweeps += gains.sweeps;
  return e;
}

// Rank 0's result from every rank's phase-0 enclosures and policy tables (gathered).
void gather_result(const DistributedOperators& ops, const Product& p, const std::vector<double>& lo,
                   const std::vector<double>& hi, const PeriodicPolicy& policy, Status status, std::uint64_t sweeps,
                   const Limits& limits, PropertyResult& res) {
  const Model& local = ops.slice().local;
  std::uint64_t owned_nodes = 0;
  for (std::uint64_t v = 0; v < p.nodes(); ++v) owned_nodes += !p.ghost(v);
  res.product_nodes = ops.sum(owned_nodes);
  res.product_rows = ops.sum(p.rows());
  res.product_entries = ops.sum(p.M.nnz());
  // Phase 0 holds one node per state (X_0 = 1), in state order.
  std::vector<double> start_lo(local.num_states()), start_hi(local.num_states());
  for (std::uint32_t s = 0; s < local.num_states(); ++s) start_lo[s] = lo[p.start[s]], start_hi[s] = hi[p.start[s]];
  const std::vector<double> all_lo = ops.gather(start_lo, 1), all_hi = ops.gather(start_hi, 1);
  const std::vector<double> initial = ops.gather(local.initial, 1);
  res.policy.actions.resize(policy.period());
  for (std::uint32_t t = 0; t < policy.period(); ++t)
    res.policy.actions[t] = ops.gather(policy.actions[t], local.schedule.fixed_count(t));
  if (ops.rank() == 0) summarise(initial, all_lo, all_hi, status, sweeps, limits, res);
}

}  // namespace

PropertyResult check_property(const DistributedOperators& ops, const Property& prop, const PropertyOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const Model& local = ops.slice().local;
  const Limits& limits = options.limits;
  if (!options.horizon.is_default())
    throw std::invalid_argument("apsolve-mpi checks PRISM's C<=k only (no horizon discount, terminal reward or values)");
  Product p;
  Mask goal, hold;
  agreed(ops, [&] {
    admit_property(local, prop, options.horizon);  // every rank: its own states' labels and rewards
    // Rank 0 also holds everyone's rules once gathered.
    const std::uint64_t k = prop.step_bound.value_or(0);
    check_memory("the property's decision rules (one per step)",
                 add_sat(rule_bytes(local.schedule, local.num_states(), k),
                         ops.rank() == 0 ? rule_bytes(local.schedule, ops.global_states(), k) : 0),
                 limits.memory_bytes());
    p = build_product(local, limits, ops.slice().columns());
    goal = lift(p, satisfying_states(local, prop.goal));
    hold = lift(p, satisfying_states(local, prop.hold));
  });
  PropertyResult res;
  res.property = prop;
  if (!prop.bounded()) {
    // A chain's P=? takes the min route, its R=? the max route (as apsolve): min and max agree,
    // and neither needs end components.
    const Enclosure e = prop.path == PathOperator::long_run ? long_run(ops, p, prop.direction != Direction::min, limits)
                        : prop.measure == Measure::reward
                            ? reach_reward(ops, p, goal, prop.direction != Direction::min, limits)
                            : unbounded_reach(ops, p, goal, hold, prop.direction == Direction::max, limits);
    gather_result(ops, p, e.lo, e.hi, policy_of(local, p, e.choice), e.status, e.sweeps, limits, res);
    res.outcome.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return res;
  }
  const TableHalo halo(ops, limits.stop);
  Limits agreed_stop = limits;  // the halo decides on interruptions, for every rank at once
  agreed_stop.stop = nullptr;
  Induction ind =
      induction(local, p, prop, goal, hold, prop.direction != Direction::min, agreed_stop, options.horizon, &halo);
  const Schedule& sc = local.schedule;
  res.steps.actions.resize(ind.steps.actions.size());
  for (std::uint64_t i = 0; i < ind.steps.actions.size(); ++i) {
    res.steps.actions[i] = ops.gather(ind.steps.actions[i], sc.fixed_count(static_cast<std::uint32_t>(i % sc.period())));
    if (i >= sc.period()) std::vector<std::uint32_t>().swap(ind.steps.actions[i]);
  }
  // The periodic policy: steps 0 .. L-1, pi^0 (available) where the horizon is shorter.
  PeriodicPolicy periodic = available_initial_policy(local);
  for (std::uint32_t t = 0; t < sc.period() && t < ind.steps.steps(); ++t) periodic.actions[t] = ind.steps.actions[t];
  gather_result(ops, p, ind.values, ind.values, periodic, Status::converged, *prop.step_bound, limits, res);
  res.outcome.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace apsolve::mpi
