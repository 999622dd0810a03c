// check_property: one solver per property kind over the product (detail.hpp), and the
// ap-solution/1 of the result. docs/algorithms.md, "Properties", says which is which.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>

#include <fmt/format.h>

#include "apsolve/properties.hpp"
#include "apsolve/table_layout.hpp"
#include "detail.hpp"

namespace apsolve {

using namespace property_detail;

// A row of node v none of whose successors is in `set` (exists where forall_reach left v out).
std::uint64_t property_detail::row_avoiding(const Product& p, std::uint64_t v, const Mask& set) {
  const auto& gs = p.M.group_start();
  const auto& rs = p.M.row_start();
  for (std::uint64_t r = gs[v]; r < gs[v + 1]; ++r) {
    bool avoids = true;
    for (std::uint64_t j = rs[r]; j < rs[r + 1] && avoids; ++j) avoids = !set[p.M.column()[j]];
    if (avoids) return r;
  }
  return kNoRow;
}

void property_detail::walk_to_exits(const Product& p, const std::vector<std::uint32_t>& class_of, Mask& placed,
                                    std::deque<std::uint64_t>& queue, std::vector<std::uint64_t>& choice) {
  const auto& rs = p.M.row_start();
  const auto& col = p.M.column();
  while (!queue.empty()) {
    const std::uint64_t v = queue.front();
    queue.pop_front();
    const std::uint32_t c = class_of[v];
    for (std::uint64_t k = p.pred_start[v]; k < p.pred_start[v + 1]; ++k) {
      const std::uint64_t r = p.pred_row[k], u = p.row_node[r];
      if (placed[u] || class_of[u] != c) continue;
      bool stays = true;
      for (std::uint64_t j = rs[r]; j < rs[r + 1] && stays; ++j) stays = class_of[col[j]] == c;
      if (!stays) continue;
      choice[u] = r, placed[u] = 1, queue.push_back(u);
    }
  }
}

// Relative value iteration on each component (made aperiodic by tau = 1/2; the gain bracketed
// by min/max of T h - h over the component's nodes, h normalised at its reference node), all
// components in one Jacobi sweep each until each meets the stopping rule: they are independent,
// so each takes the iterations it would take alone. A halo (src/mpi) refreshes the ghost nodes'
// h and agrees on the brackets and the reference values.
Gains property_detail::component_gains(const Product& p, const std::vector<std::uint32_t>& ec, std::uint32_t M,
                                       const std::vector<std::uint64_t>& ref, bool maximise, const Limits& limits,
                                       const GainHalo* halo) {
  const std::uint64_t N = p.nodes();
  const auto& gs = p.M.group_start();
  const auto& rs = p.M.row_start();
  const auto& col = p.M.column();
  const auto& val = p.M.value();
  std::vector<std::uint64_t> member_start(M + 1, 0), members;
  for (std::uint64_t v = 0; v < N; ++v)
    if (!p.ghost(v) && ec[v] != kNone) ++member_start[ec[v] + 1];
  for (std::uint32_t m = 0; m < M; ++m) member_start[m + 1] += member_start[m];
  members.resize(member_start[M]);
  std::vector<std::uint64_t> fill(member_start.begin(), member_start.end() - 1);
  for (std::uint64_t v = 0; v < N; ++v)
    if (!p.ghost(v) && ec[v] != kNone) members[fill[ec[v]]++] = v;
  Gains g;
  g.lo.assign(M, 0.0), g.hi.assign(M, 0.0);
  g.stay_choice.assign(N, kNoRow);
  std::vector<double> h(N, 0.0), hn(N, 0.0), lo, hi, at_ref;
  std::vector<std::uint32_t> active(M);
  for (std::uint32_t m = 0; m < M; ++m) active[m] = m;
  const double tau = 0.5, inf = HUGE_VAL;
  const std::uint64_t cap = limits.max_iterations.value_or(10'000'000);
  const auto start = std::chrono::steady_clock::now();
  for (std::uint64_t it = 0; !active.empty(); ++it) {
    if (halo ? halo->stopped() : limits.stop && limits.stop->load()) { g.status = Status::interrupted; break; }
    if (it >= cap) { g.status = Status::iteration_limit; break; }
    if (halo) halo->refresh(h);
    const std::size_t n = active.size();
    lo.assign(n, inf), hi.assign(n, -inf), at_ref.assign(n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t m = active[i];
      for (std::uint64_t k = member_start[m]; k < member_start[m + 1]; ++k) {
        const std::uint64_t v = members[k];
        double opt = maximise ? -inf : inf;
        for (std::uint64_t r = gs[v]; r < gs[v + 1]; ++r) {
          bool stays = true;
          double q = p.reward[r] + (1 - tau) * h[v];
          for (std::uint64_t j = rs[r]; j < rs[r + 1] && stays; ++j)
            stays = ec[col[j]] == m, q += tau * val[j] * h[col[j]];
          if (!stays) continue;
          if (maximise ? q > opt : q < opt) opt = q, g.stay_choice[v] = r;
        }
        hn[v] = opt;
        lo[i] = std::min(lo[i], opt - h[v]), hi[i] = std::max(hi[i], opt - h[v]);
      }
      if (ref[m] != kNoRow) at_ref[i] = hn[ref[m]];  // elsewhere: another rank's
    }
    if (halo) halo->agree(lo, hi, at_ref);
    g.sweeps += n;
    std::size_t kept = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t m = active[i];
      for (std::uint64_t k = member_start[m]; k < member_start[m + 1]; ++k) h[members[k]] = hn[members[k]] - at_ref[i];
      g.lo[m] = lo[i], g.hi[m] = hi[i];
      if (!(hi[i] - lo[i] <= 0.5 * allowed_width(limits.tolerance_kind, limits.tolerance, lo[i], hi[i])))
        active[kept++] = m;
    }
    active.resize(kept);
    report_sweep(limits, "relative value iteration", g.sweeps, start, [&] {
      double w = 0.0;
      for (std::uint32_t m = 0; m < M; ++m) w = std::max(w, g.hi[m] - g.lo[m]);
      return w;
    });
  }
  return g;
}

namespace {

constexpr double kInf = HUGE_VAL;

// The per-node outcome of an unbounded solve: enclosure and the chosen product row.
struct NodeValues {
  std::vector<double> lo, hi;
  std::vector<std::uint64_t> choice;  // product row per node (kNoRow: the node's first row)
  Status status = Status::converged;
  std::uint64_t sweeps = 0;
};

NodeValues fixed_values(const Product& p) {
  NodeValues nv;
  nv.lo.assign(p.nodes(), 0.0);
  nv.hi.assign(p.nodes(), 0.0);
  nv.choice.assign(p.nodes(), kNoRow);
  return nv;
}

// Copies a solved system into the node values and the classes' choices into their nodes.
// A class that collapsed an end component exits through the chosen row's node; the other
// members walk to it on rows that stay in the class (a backward search from the exit).
void take(const Product& p, const System& sys, const Iteration& it, NodeValues& nv,
          const std::vector<std::uint64_t>* stay_choice = nullptr) {
  const std::uint64_t N = p.nodes();
  std::deque<std::uint64_t> queue;
  Mask placed(N, 0);
  for (std::uint64_t v = 0; v < N; ++v) {
    const std::uint32_t c = sys.class_of[v];
    if (c == kNone) {
      nv.lo[v] = nv.hi[v] = sys.fixed[v];
      continue;
    }
    nv.lo[v] = it.lo[c], nv.hi[v] = it.hi[c];
    if (sys.class_start[c] == sys.class_start[c + 1]) continue;
    const std::uint64_t r = sys.source_row[it.best[c]];
    if (r == kNoRow) {  // remain in the component: its own optimal rows
      if (stay_choice) nv.choice[v] = (*stay_choice)[v];
      placed[v] = 1;
    } else if (p.row_node[r] == v) {
      nv.choice[v] = r, placed[v] = 1, queue.push_back(v);
    }
  }
  walk_to_exits(p, sys.class_of, placed, queue, nv.choice);
  nv.status = it.status;
  nv.sweeps += it.sweeps;
}

// Classes: end component id where `ec` names one, else a class of its own for `unknown`
// nodes; kNone for the rest.
std::uint32_t classes_of(const Mask& unknown, const std::vector<std::uint32_t>& ec, std::uint32_t ec_count,
                         std::vector<std::uint32_t>& cls) {
  std::uint32_t C = ec_count;
  cls.assign(unknown.size(), kNone);
  for (std::uint64_t v = 0; v < unknown.size(); ++v)
    if (unknown[v]) cls[v] = !ec.empty() && ec[v] != kNone ? ec[v] : C++;
  return C;
}


// P[hold U goal], unbounded.
NodeValues reach(const Product& p, const Mask& goal, Mask hold, bool maximise, const Limits& limits) {
  const std::uint64_t N = p.nodes();
  for (std::uint64_t v = 0; v < N; ++v) hold[v] = hold[v] && !goal[v];
  NodeValues nv = fixed_values(p);
  std::vector<double> fixed(N, 0.0);
  Mask unknown(N, 0);
  std::vector<std::uint32_t> ec, cls;
  std::uint32_t ec_count = 0;
  if (maximise) {
    const Mask can = exists_reach(p, goal, hold);
    std::vector<std::uint64_t> via(N, kNoRow);
    const Mask one = prob1_exists(p, goal, hold, via);
    for (std::uint64_t v = 0; v < N; ++v) {
      fixed[v] = one[v] ? 1.0 : 0.0;
      unknown[v] = can[v] && !one[v];
      if (one[v] && !goal[v]) nv.choice[v] = via[v];
    }
    ec = end_components(p, unknown, {}, ec_count);  // Pmax is constant on each: collapse
  } else {
    const Mask positive = forall_reach(p, goal, hold);
    Mask zero(N);
    for (std::uint64_t v = 0; v < N; ++v) zero[v] = !positive[v];
    std::vector<std::uint64_t> via(N, kNoRow);
    const Mask fails = exists_reach(p, zero, hold, {}, &via);
    for (std::uint64_t v = 0; v < N; ++v) {
      fixed[v] = fails[v] ? 0.0 : 1.0;
      unknown[v] = positive[v] && fails[v];
      if (zero[v] && hold[v]) nv.choice[v] = row_avoiding(p, v, positive);
    }
  }
  const std::uint32_t C = classes_of(unknown, ec, ec_count, cls);
  const System sys = make_system(p, cls, C, fixed, {}, false, limits.threads);
  take(p, sys, iterate(sys, maximise, 0.0, 1.0, true, limits), nv);
  return nv;
}

Mask complement(const Mask& m) {
  Mask out(m.size());
  for (std::size_t i = 0; i < m.size(); ++i) out[i] = !m[i];
  return out;
}

// R[F goal]: infinite where the goal is not reached almost surely (Rmin: by no policy, Rmax: by
// some policy); exactly 0 where no reward can be earned on the way (Rmax: no positive-reward
// row is reachable before the goal; Rmin: some policy reaches the goal almost surely on
// zero-reward rows), decided on the graph as the infinite ones are, so that no iteration's
// rounding term enters their enclosure; optimistic value iteration on the rest.
NodeValues reach_reward(const Product& p, const Mask& goal, bool maximise, const Limits& limits) {
  const std::uint64_t N = p.nodes();
  const Mask hold = complement(goal);
  NodeValues nv = fixed_values(p);
  std::vector<double> fixed(N, 0.0);
  Mask finite(N), unknown(N), row_ok, free;  // free: value 0, outside the goal
  std::vector<std::uint32_t> ec, cls;
  std::uint32_t ec_count = 0;
  if (maximise) {  // finite iff Pmin(F goal) = 1; no end component outside the goal there
    const Mask positive = forall_reach(p, goal, hold);
    const Mask zero = complement(positive);
    std::vector<std::uint64_t> via(N, kNoRow);
    const Mask fails = exists_reach(p, zero, hold, {}, &via);
    Mask earns(N, 0);
    for (std::uint64_t r = 0; r < p.rows(); ++r) earns[p.row_node[r]] |= hold[p.row_node[r]] && p.reward[r] > 0.0;
    const Mask earning = exists_reach(p, earns, hold);
    free.assign(N, 0);
    for (std::uint64_t v = 0; v < N; ++v) {
      finite[v] = !fails[v];
      free[v] = finite[v] && hold[v] && !earning[v];
      if (zero[v] && hold[v]) nv.choice[v] = row_avoiding(p, v, positive);
      else if (fails[v] && hold[v]) nv.choice[v] = via[v];  // towards the avoiding nodes
    }
  } else {  // finite iff Pmax(F goal) = 1; only rows that keep it so; zero-reward cycles collapse
    std::vector<std::uint64_t> via(N, kNoRow);
    finite = prob1_exists(p, goal, hold, via);
    const auto& rs = p.M.row_start();
    row_ok.assign(p.rows(), 0);
    Mask zero_row(p.rows(), 0), inside(N);
    for (std::uint64_t r = 0; r < p.rows(); ++r) {
      bool ok = true;
      for (std::uint64_t j = rs[r]; j < rs[r + 1] && ok; ++j) ok = finite[p.M.column()[j]];
      row_ok[r] = ok;
      zero_row[r] = ok && p.reward[r] == 0.0;
    }
    std::vector<std::uint64_t> free_via(N, kNoRow);
    free = prob1_exists(p, goal, hold, free_via, zero_row);
    for (std::uint64_t v = 0; v < N; ++v) {
      free[v] = free[v] && hold[v];
      if (free[v]) nv.choice[v] = free_via[v];
      inside[v] = finite[v] && hold[v] && !free[v];
    }
    ec = end_components(p, inside, zero_row, ec_count);
  }
  for (std::uint64_t v = 0; v < N; ++v) {
    fixed[v] = finite[v] ? 0.0 : kInf;
    unknown[v] = finite[v] && !goal[v] && !free[v];
  }
  const std::uint32_t C = classes_of(unknown, ec, ec_count, cls);
  const System sys = make_system(p, cls, C, fixed, row_ok, true, limits.threads);
  take(p, sys, iterate(sys, maximise, 0.0, 0.0, false, limits), nv);
  return nv;
}

// R[LRA]: the best gain of each maximal end component (component_gains), then the best
// reachability-weighted gain on the quotient where each component may "stay" for its gain.
NodeValues long_run(const Product& p, bool maximise, const Limits& limits) {
  const std::uint64_t N = p.nodes();
  NodeValues nv = fixed_values(p);
  std::uint32_t M = 0;
  const std::vector<std::uint32_t> ec = end_components(p, Mask(N, 1), {}, M);
  std::vector<std::uint64_t> ref(M, kNoRow);  // each component's first node
  for (std::uint64_t v = N; v-- > 0;)
    if (ec[v] != kNone) ref[ec[v]] = v;
  const Gains g = component_gains(p, ec, M, ref, maximise, limits);
  std::vector<std::uint32_t> cls;
  const std::uint32_t C = classes_of(Mask(N, 1), ec, M, cls);
  std::vector<double> slo(C, std::nan("")), shi(C, std::nan(""));
  double lo0 = kInf, hi0 = -kInf;
  for (std::uint32_t m = 0; m < M; ++m) {
    slo[m] = g.lo[m], shi[m] = g.hi[m];
    lo0 = std::min(lo0, g.lo[m]), hi0 = std::max(hi0, g.hi[m]);
  }
  const System sys = make_system(p, cls, C, std::vector<double>(N, 0.0), {}, false, limits.threads, slo, shi);
  Iteration it = iterate(sys, maximise, lo0, hi0, true, limits);
  take(p, sys, it, nv, &g.stay_choice);
  if (g.status != Status::converged) nv.status = g.status;
  nv.sweeps += g.sweeps;
  return nv;
}

}  // namespace

// pi^0 made executable under the model's mask: the entries no node decides.
PeriodicPolicy property_detail::available_initial_policy(const Model& model) {
  const TableLayout layout(model.schedule, model.num_states());
  PeriodicPolicy pi = layout.initial_policy();
  layout.make_available(model, pi);
  return pi;
}

std::uint64_t property_detail::rule_bytes(const Schedule& sc, std::uint32_t states, std::uint64_t k) {
  std::uint64_t rule_entries = 0;
  for (std::uint64_t i = 0; i < k && rule_entries <= (1ull << 40); ++i)
    rule_entries += std::uint64_t{states} * sc.fixed_count(static_cast<std::uint32_t>(i % sc.period()));
  return mul_sat(rule_entries, 4);
}

Induction property_detail::induction(const Model& model, const Product& p, const Property& prop, const Mask& goal,
                                     const Mask& hold, bool maximise, const Limits& limits,
                                     const HorizonOptions& horizon, const Halo* halo) {
  const Schedule& sc = model.schedule;
  const std::uint64_t k = *prop.step_bound, N = p.nodes();
  auto phase_nodes = [&](std::uint64_t i) { return p.offset[i % p.period + 1] - p.offset[i % p.period]; };
  std::uint64_t value_entries = 0;
  for (std::uint64_t i = 0; horizon.keep_values && i <= k && value_entries <= (1ull << 40); ++i)
    value_entries += phase_nodes(i);
  check_memory(horizon.keep_values ? "the property's decision rules and values (one per step)"
                                   : "the property's decision rules (one per step)",
               add_sat(rule_bytes(sc, p.states, k), mul_sat(value_entries, 8)), limits.memory_bytes());
  const bool reward = prop.measure == Measure::reward;
  const auto& gs = p.M.group_start();
  const auto& rs = p.M.row_start();
  const auto& col = p.M.column();
  const auto& val = p.M.value();
  std::vector<double> next(N), cur(N);
  Mask decided;
  for (std::uint64_t v = 0; v < N; ++v)  // a ghost's value comes from its owner
    next[v] = p.ghost(v) ? 0.0
              : reward   ? (horizon.terminal.empty() ? 0.0 : horizon.terminal[p.state[v]])
                         : (goal[v] ? 1.0 : 0.0);
  Induction out;
  out.steps.actions.resize(k);
  const PeriodicPolicy base = available_initial_policy(model);
  auto keep = [&](std::uint64_t i, const std::vector<double>& at) {
    if (!horizon.keep_values) return;
    const std::uint32_t t = static_cast<std::uint32_t>(i % p.period);
    out.step_values[i].assign(at.begin() + static_cast<std::ptrdiff_t>(p.offset[t]),
                              at.begin() + static_cast<std::ptrdiff_t>(p.offset[t + 1]));
  };
  if (horizon.keep_values) out.step_values.resize(k + 1);
  keep(k, next);
  for (std::uint64_t i = k; i-- > 0;) {
    if (limits.stop && limits.stop->load()) throw Interrupted();
    const std::uint32_t t = static_cast<std::uint32_t>(i % p.period), X = sc.fixed_count(t);
    if (halo) {  // step i reads step i + 1's values, of phase u, the ghosts' from their owners
      const std::uint32_t u = (t + 1) % p.period;
      halo->exchange(u, std::span<double>(next.data() + p.offset[u], p.offset[u + 1] - p.offset[u]));
    }
    auto& rule = out.steps.actions[i];
    rule = base.actions[t];  // what no node decides: pi^0's (available) entry
    decided.assign(rule.size(), 0);
    for (std::uint64_t v = p.offset[t]; v < p.offset[t + 1]; ++v) {
      if (p.ghost(v)) continue;  // another rank's
      const std::uint64_t e = std::uint64_t{p.state[v]} * X + p.fixed[v];
      if (!reward && (goal[v] || !hold[v])) { cur[v] = goal[v] ? 1.0 : 0.0; continue; }
      double opt = maximise ? -kInf : kInf;
      std::uint64_t arg = gs[v];
      for (std::uint64_t r = gs[v]; r < gs[v + 1]; ++r) {
        double q = reward ? p.reward[r] : 0.0;
        if (horizon.discount == 1.0) {  // PRISM's C<=k, summed in this order since it existed
          for (std::uint64_t j = rs[r]; j < rs[r + 1]; ++j) q += val[j] * next[col[j]];
        } else {
          double expect = 0.0;
          for (std::uint64_t j = rs[r]; j < rs[r + 1]; ++j) expect += val[j] * next[col[j]];
          q += horizon.discount * expect;
        }
        if (maximise ? q > opt : q < opt) opt = q, arg = r;
      }
      cur[v] = opt;
      if (!decided[e]) rule[e] = p.action[arg], decided[e] = 1;  // a triple's first node decides
    }
    keep(i, cur);
    std::swap(cur, next);
  }
  out.values = std::move(next);
  return out;
}

PeriodicPolicy property_detail::policy_of(const Model& model, const Product& p, const std::vector<std::uint64_t>& choice) {
  const Schedule& sc = model.schedule;
  PeriodicPolicy pi = available_initial_policy(model);
  for (std::uint32_t t = 0; t < p.period; ++t) {
    const std::uint32_t X = sc.fixed_count(t);
    Mask decided(pi.actions[t].size(), 0);
    for (std::uint64_t v = p.offset[t]; v < p.offset[t + 1]; ++v) {
      if (p.ghost(v)) continue;  // another rank's
      const std::uint64_t e = std::uint64_t{p.state[v]} * X + p.fixed[v], r = choice[v];
      if (r == kNoRow || decided[e]) continue;  // a triple's first node decides
      decided[e] = 1;
      pi.actions[t][e] = p.action[r];
    }
  }
  return pi;
}

namespace {

void check_rewards(const Model& model, const Property& prop) {
  for (std::uint64_t r = 0; r < model.reward.size(); ++r)
    if (model.reward[r] < 0.0) {
      const auto s = static_cast<std::uint32_t>(r / model.num_actions());
      const auto a = static_cast<std::uint32_t>(r % model.num_actions());
      throw PropertyError(prop.direction_column,
                          fmt::format("R[F] needs rewards that are not negative: state \"{}\" with "
                                      "action {} has reward {}", model.states[s], model.action_label(a),
                                      model.reward[r]));
    }
}

// HorizonOptions other than PRISM's C<=k apply to C<=k only.
void check_horizon(const Model& model, const Property& prop, const HorizonOptions& h) {
  if (h.is_default()) return;
  if (prop.path != PathOperator::cumulative)
    throw std::invalid_argument("a discount, terminal reward or per-step values apply to R[C<=k] only, not to " +
                                prop.text);
  if (!(h.discount > 0.0 && h.discount <= 1.0))
    throw std::invalid_argument(fmt::format("the horizon's discount must be in (0, 1], got {}", h.discount));
  if (!h.terminal.empty() && h.terminal.size() != model.num_states())
    throw std::invalid_argument(fmt::format("the terminal reward needs one value per state ({}), got {}",
                                            model.num_states(), h.terminal.size()));
  for (std::size_t s = 0; s < h.terminal.size(); ++s)
    if (!std::isfinite(h.terminal[s]))
      throw std::invalid_argument(fmt::format("the terminal reward of state \"{}\" is {}, not a finite number",
                                              model.states[s], h.terminal[s]));
}

}  // namespace

void property_detail::summarise(const std::vector<double>& initial, const std::vector<double>& lo,
                                const std::vector<double>& hi, Status status, std::uint64_t sweeps, const Limits& limits,
                                PropertyResult& res) {
  const std::size_t S = initial.size();
  res.values.resize(S), res.lower_values.resize(S), res.upper_values.resize(S);
  res.result = res.lower = res.upper = 0.0;
  res.tolerance = limits.tolerance, res.tolerance_kind = limits.tolerance_kind;
  double width = 0.0;
  bool infinite = false, met = true;
  for (std::size_t s = 0; s < S; ++s) {
    res.lower_values[s] = lo[s], res.upper_values[s] = hi[s];
    res.values[s] = std::isinf(lo[s]) ? kInf : lo[s] + 0.5 * (hi[s] - lo[s]);
    if (!std::isinf(lo[s])) {
      width = std::max(width, hi[s] - lo[s]);
      met = met && hi[s] - lo[s] <= allowed_width(limits.tolerance_kind, limits.tolerance, lo[s], hi[s]);
    }
    if (initial[s] > 0) {
      infinite = infinite || std::isinf(lo[s]);
      res.result += initial[s] * res.values[s];
      res.lower += initial[s] * lo[s];
      res.upper += initial[s] * hi[s];
    }
  }
  if (infinite) res.result = res.lower = res.upper = kInf;
  res.outcome.status = status;
  if (status == Status::converged && !met) res.outcome.status = Status::iteration_limit;
  res.outcome.error_bound = width;
  res.outcome.iterations = sweeps;
  res.outcome.sweeps = sweeps;
}

void property_detail::admit_property(const Model& model, const Property& prop, const HorizonOptions& horizon) {
  (void)satisfying_states(model, prop.goal);  // an unknown label is refused here
  (void)satisfying_states(model, prop.hold);
  if (prop.direction == Direction::unique && model.num_actions() > 1)
    throw PropertyError(prop.direction_column,
                        fmt::format("{}=? needs a Markov chain (one action per state); this model has {} "
                                    "joint actions: ask for {}min or {}max",
                                    prop.measure == Measure::probability ? "P" : "R", model.num_actions(),
                                    prop.measure == Measure::probability ? "P" : "R",
                                    prop.measure == Measure::probability ? "P" : "R"));
  if (prop.measure == Measure::reward && prop.path == PathOperator::eventually) check_rewards(model, prop);
  check_horizon(model, prop, horizon);
}

namespace {

// own_product: p is build_product's (one node per (t, s, x)), so its chain is the policy's.
PropertyResult solve_on(const Model& model, const Property& prop, const Product& p, const PropertyOptions& options,
                        std::chrono::steady_clock::time_point t0, bool own_product) {
  const Limits& limits = options.limits;
  const std::vector<char> goal_states = satisfying_states(model, prop.goal);
  const std::vector<char> hold_states = satisfying_states(model, prop.hold);
  const bool maximise = prop.direction != Direction::min;
  const Mask goal = lift(p, goal_states), hold = lift(p, hold_states);
  PropertyResult res;
  res.property = prop;
  res.product_nodes = p.nodes();
  res.product_rows = p.rows();
  res.product_entries = p.M.nnz();
  NodeValues nv;
  if (prop.bounded()) {
    Induction ind = induction(model, p, prop, goal, hold, maximise, limits, options.horizon);
    nv.lo = ind.values;
    nv.hi = std::move(ind.values);
    res.steps = std::move(ind.steps);
    res.step_values = std::move(ind.step_values);
    res.policy = available_initial_policy(model);
    for (std::uint32_t t = 0; t < p.period && t < res.steps.steps(); ++t) res.policy.actions[t] = res.steps.actions[t];
    nv.status = Status::converged;
    nv.sweeps = *prop.step_bound;
  } else {
    if (prop.path == PathOperator::long_run) nv = long_run(p, maximise, limits);
    else if (prop.measure == Measure::reward) nv = reach_reward(p, goal, maximise, limits);
    else nv = reach(p, goal, hold, maximise, limits);
    res.policy = policy_of(model, p, nv.choice);
    if (prop.path == PathOperator::long_run && own_product && options.chain_bias) {
      ChainBias b = chain_bias(p, nv.choice, p.start[0], limits.memory_bytes());
      res.recurrent_classes = b.recurrent_classes;
      res.policy_gain = b.gain;
      for (std::uint32_t s = 0; s < model.num_states() && !b.h.empty(); ++s)
        res.relative_values.push_back(b.h[p.start[s]]);
    }
  }

  std::vector<double> lo(model.num_states()), hi(model.num_states());
  for (std::uint32_t s = 0; s < model.num_states(); ++s) lo[s] = nv.lo[p.start[s]], hi[s] = nv.hi[p.start[s]];
  summarise(model.initial, lo, hi, nv.status, nv.sweeps, limits, res);
  res.outcome.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace

PropertyResult check_property(const Model& model, const Property& prop, const PropertyOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  admit_property(model, prop, options.horizon);
  return solve_on(model, prop, build_product(model, options.limits), options, t0, true);
}

PropertyResult check_property_on(const Model& model, const Property& prop, PropertyMdp mdp,
                                 const PropertyOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  admit_property(model, prop, options.horizon);
  return solve_on(model, prop, finish_product(model, std::move(mdp), options.limits.threads), options, t0, false);
}

PropertyResult check_property(const Model& model, const std::string& text, const PropertyOptions& options) {
  return check_property(model, parse_property(text), options);
}

}  // namespace apsolve
