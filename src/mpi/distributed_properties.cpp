// Property checking over MPI (docs/mpi.md, "Properties"): each rank builds the library's product
// over (phase, state, held values) for its own states, with its ghost states as row-less ghost
// nodes. Bounded properties: the library's backward induction on it, the ghost rows of each
// step's values through the phase tables' VecScatter, one exchange per step. Pmin of F and U:
// the probability-0/1 sets as distributed fixpoints, then interval iteration. Rank 0 gathers
// the values and the policy and sums the result as check_property does.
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
  // row (every = false: exists_reach) or by every row (forall_reach). Ghost entries valid too.
  Mask reach(const Mask& target, const Mask& allowed, bool every) const {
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
        for (std::uint64_t r = gs[v]; r < gs[v + 1]; ++r) {
          bool row_hits = false;
          for (std::uint64_t j = rs[r]; j < rs[r + 1] && !row_hits; ++j) row_hits = in[col[j]] != 0.0;
          if (row_hits != every) {
            hit = row_hits;
            break;
          }
        }
        if (hit) in[v] = 1.0, mine = true;
      }
      changed = ops_.any(mine);
    }
    Mask out(p_.nodes());
    for (std::uint64_t v = 0; v < p_.nodes(); ++v) out[v] = in[v] != 0.0;
    return out;
  }

private:
  const DistributedOperators& ops_;
  const Product& p_;
  const std::atomic<bool>* stop_;
};

}  // namespace

std::optional<std::string> undistributed(const Property& prop) {
  if (prop.bounded()) return std::nullopt;
  // Pmin needs no end components (a policy staying in one has probability 0: in the 0 set);
  // P=? is a Markov chain's, where min and max agree.
  if (prop.measure == Measure::probability && prop.direction != Direction::max && prop.path != PathOperator::long_run)
    return std::nullopt;
  const char* what = prop.path == PathOperator::long_run ? "the long-run average (LRA, S)"
                     : prop.measure == Measure::reward   ? "the expected reward until a goal (R[F])"
                                                         : "unbounded maximal reachability (Pmax, P of F and U)";
  return fmt::format("{} is not distributed: it needs the maximal end components of the product (an SCC "
                     "decomposition), which apsolve-mpi does not split over ranks; the step-bounded properties "
                     "(F<=k, U<=k, C<=k) and Pmin of F and U are. Run apsolve MODEL --property '{}' (docs/mpi.md)",
                     what, prop.text);
}

namespace {

// Pmin(hold U goal) as check.cpp's `reach` poses it for min: positive = forall_reach(goal, hold),
// zero = the rest, fails = exists_reach(zero, hold); fixed 0 on fails outside positive, 1 off
// fails, and interval iteration from [0, 1] on the rest (no end component there: staying in one
// avoids the goal, so its nodes are in zero), phases L-1 .. 0 per sweep, lo and hi exchanged
// before each phase reads its successor phase. choice: the rows the policy takes.
struct Enclosure {
  std::vector<double> lo, hi;
  std::vector<std::uint64_t> choice;
  Status status = Status::iteration_limit;
  std::uint64_t sweeps = 0;
};

Enclosure min_reach(const DistributedOperators& ops, const Product& p, const Mask& goal, Mask hold,
                    const Limits& limits) {
  const std::uint64_t N = p.nodes();
  for (std::uint64_t v = 0; v < N; ++v) hold[v] = hold[v] && !goal[v];
  const Fixpoints fix(ops, p, limits.stop);
  const Mask positive = fix.reach(goal, hold, true);
  Mask zero(N);
  for (std::uint64_t v = 0; v < N; ++v) zero[v] = !positive[v];
  const Mask fails = fix.reach(zero, hold, false);
  Enclosure e;
  e.lo.assign(N, 0.0), e.hi.assign(N, 0.0), e.choice.assign(N, kNoRow);
  Mask unknown(N, 0);
  for (std::uint64_t v = 0; v < N; ++v) {
    if (p.ghost(v)) continue;
    unknown[v] = positive[v] && fails[v];
    e.lo[v] = fails[v] ? 0.0 : 1.0, e.hi[v] = unknown[v] ? 1.0 : e.lo[v];
    if (zero[v] && hold[v]) e.choice[v] = row_avoiding(p, v, positive);
  }
  const auto& gs = p.M.group_start();
  const auto& rs = p.M.row_start();
  const auto& col = p.M.column();
  const auto& val = p.M.value();
  const std::uint64_t cap = limits.max_iterations.value_or(10'000'000);
  while (e.sweeps < cap) {
    if (ops.any(limits.stop && limits.stop->load())) throw Interrupted();
    ++e.sweeps;
    double width = 0.0;
    for (std::uint32_t t = p.period; t-- > 0;) {
      const std::uint32_t u = (t + 1) % p.period;
      ops.exchange(u, block(p, e.lo, u)), ops.exchange(u, block(p, e.hi, u));
      for (std::uint64_t v = p.offset[t]; v < p.offset[t + 1]; ++v) {
        if (!unknown[v]) continue;
        double lo = HUGE_VAL, hi = HUGE_VAL;
        std::uint64_t arg = gs[v];
        for (std::uint64_t r = gs[v]; r < gs[v + 1]; ++r) {
          double ql = 0.0, qh = 0.0;
          for (std::uint64_t j = rs[r]; j < rs[r + 1]; ++j) ql += val[j] * e.lo[col[j]], qh += val[j] * e.hi[col[j]];
          if (ql < lo) lo = ql, arg = r;
          hi = std::min(hi, qh);
        }
        e.lo[v] = lo, e.hi[v] = std::max(hi, lo);  // both stay sound; rounding may cross them where they meet
        e.choice[v] = arg;
        width = std::max(width, e.hi[v] - e.lo[v]);
      }
    }
    if (ops.max(width) <= limits.tolerance) {
      e.status = Status::converged;
      break;
    }
  }
  return e;
}

// Rank 0's result from every rank's phase-0 enclosures and policy tables (gathered).
void gather_result(const DistributedOperators& ops, const Product& p, const std::vector<double>& lo,
                   const std::vector<double>& hi, const PeriodicPolicy& policy, Status status, std::uint64_t sweeps,
                   double tolerance, PropertyResult& res) {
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
  if (ops.rank() == 0) summarise(initial, all_lo, all_hi, status, sweeps, tolerance, res);
}

}  // namespace

PropertyResult check_property(const DistributedOperators& ops, const Property& prop, const PropertyOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (auto why = undistributed(prop)) throw std::invalid_argument(*why);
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
    const Enclosure e = min_reach(ops, p, goal, hold, limits);
    gather_result(ops, p, e.lo, e.hi, policy_of(local, p, e.choice), e.status, e.sweeps, limits.tolerance, res);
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
  gather_result(ops, p, ind.values, ind.values, periodic, Status::converged, *prop.step_bound, limits.tolerance, res);
  res.outcome.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace apsolve::mpi
