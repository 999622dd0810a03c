// The exhaustive baseline of Section 3: every open-loop c-persistent action sequence over one
// period is a macro-action (prod_k n_k^(L/c_k) of them: factor k takes L/c_k values, one per
// block of c_k steps). The macro MDP has the model's states, the L-step transition and
// discounted reward of each sequence (sparse forward propagation through P), discount
// gamma^L; its value is exactly the value of executing the chosen sequences open-loop.
//
// Under a mask (docs/algorithms.md, "State-dependent choices") a macro-action is a sequence of
// proposals q_0 .. q_{L-1} fixed at phase 0, each executed by the rule in every state it reaches
// (executed_action, model.hpp: the proposal where it is a candidate, else the lowest-index
// candidate), so that no sequence takes an unavailable pair. The sequences of a state are
// enumerated depth first: at step t the proposals are the candidates of the states the
// sequence may be in, one per distinct set of executed actions. Without a mask these are
// exactly the c-persistent sequences; on a deterministic model, every action sequence the rule
// allows, so that the open-loop optimum is the closed-loop one.
//
// Output policy: the macro policy (per state, its L proposals) goes to extra["macro_policy"].
// `policy` is its closed-loop projection: tracing each state's sequence through every
// reachable (t, s_t, fixed part) node and setting pi_t there. When no two traces disagree
// (always on deterministic models) it executes exactly the same actions, policy_exact is true
// and the objective is its value; otherwise policy_exact is false and the projection's own
// exact value is reported as extra["policy_objective"].
#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>

#include "baselines/common.hpp"

namespace apsolve {

using namespace baseline_detail;

namespace {

// Where a macro-action's execution may be after some steps: the state, the action executed
// last (whose fixed part the next step holds) and the probability.
struct Branch {
  std::uint32_t s, prev;
  double p;
};

// Executes proposal q at step t from `here`: the executed action of each branch into `acts`,
// the step's discounted reward added to r, the merged successors into `there`.
void execute_step(const Model& model, std::uint32_t t, double disc, const std::vector<Branch>& here, std::uint32_t q,
                  std::vector<std::uint32_t>& acts, double& r, std::vector<Branch>& there) {
  const Schedule& sc = model.schedule;
  const TransitionMatrix& P = model.transitions;
  acts.clear(), there.clear();
  for (const Branch& b : here) {
    const std::uint32_t a = executed_action(model, t, b.s, sc.fixed_part(t, b.prev), q);
    acts.push_back(a);
    const std::uint64_t row = model.row(b.s, a);
    r += disc * b.p * model.reward[row];
    for (std::uint64_t j = P.row_start()[row]; j < P.row_start()[row + 1]; ++j)
      if (P.value()[j] > 0) there.push_back({P.column()[j], a, b.p * P.value()[j]});
  }
  std::sort(there.begin(), there.end(), [](const Branch& x, const Branch& y) { return x.s != y.s ? x.s < y.s : x.prev < y.prev; });
  std::size_t n = 0;
  for (std::size_t i = 0; i < there.size(); ++i)
    if (n > 0 && there[n - 1].s == there[i].s && there[n - 1].prev == there[i].prev) there[n - 1].p += there[i].p;
    else there[n++] = there[i];
  there.resize(n);
}

// Every macro-action of state s0 (see the header), depth first, proposals ascending: leaf(seq,
// reward, branches) at the end of the period. Stops early when leaf returns false.
bool for_each_macro(const Model& model, std::uint32_t s0,
                    const std::function<bool(const std::vector<std::uint32_t>&, double, const std::vector<Branch>&)>& leaf) {
  const Schedule& sc = model.schedule;
  const std::uint32_t L = sc.period();
  std::vector<std::uint32_t> seq(L), cand, proposals;
  std::vector<std::vector<Branch>> level(L + 1);
  std::vector<std::vector<std::vector<std::uint32_t>>> seen(L);  // executed-action sets tried per level
  std::vector<double> reward(L + 1, 0.0), disc(L, 1.0);
  for (std::uint32_t t = 1; t < L; ++t) disc[t] = disc[t - 1] * model.discount;
  level[0] = {{s0, 0, 1.0}};
  std::vector<std::uint32_t> acts;
  std::function<bool(std::uint32_t)> grow = [&](std::uint32_t t) {
    if (t == L) return leaf(seq, reward[L], level[L]);
    proposals.clear();
    for (const Branch& b : level[t]) {
      candidates(model, t, b.s, sc.fixed_part(t, b.prev), cand);
      proposals.insert(proposals.end(), cand.begin(), cand.end());
    }
    std::sort(proposals.begin(), proposals.end());
    proposals.erase(std::unique(proposals.begin(), proposals.end()), proposals.end());
    const std::vector<std::uint32_t> mine = proposals;  // `proposals` is reused deeper down
    seen[t].clear();
    for (const std::uint32_t q : mine) {
      reward[t + 1] = reward[t];
      execute_step(model, t, disc[t], level[t], q, acts, reward[t + 1], level[t + 1]);
      if (model.has_mask()) {  // without one, every proposal is executed as itself in every branch
        if (std::find(seen[t].begin(), seen[t].end(), acts) != seen[t].end()) continue;  // the same sequence
        seen[t].push_back(acts);
      }
      seq[t] = q;
      if (!grow(t + 1)) return false;
    }
    return true;
  };
  return grow(0);
}

}  // namespace

std::uint64_t macro_action_count(const Model& model) {
  const Schedule& sc = model.schedule;
  std::uint64_t n = 1;
  for (std::uint32_t k = 0; k < sc.num_factors(); ++k)
    for (std::uint32_t j = 0; j < sc.period() / sc.persistence()[k]; ++j) n = mul_sat(n, sc.sizes()[k]);
  return n;
}

BaselineSize exhaustive_size(const Model& model) {
  const std::uint64_t widest = std::max<std::uint64_t>(1, model.transitions.max_row_length());
  std::uint64_t reach = 1;  // successors after L steps, at most |S|
  for (std::uint32_t t = 0; t < model.period() && reach < model.num_states(); ++t) reach = mul_sat(reach, widest);
  reach = std::min<std::uint64_t>(reach, model.num_states());
  BaselineSize z;
  z.states = model.num_states();
  z.actions = mul_sat(z.states, macro_action_count(model));
  z.entries = mul_sat(z.actions, reach);
  z.bytes = mdp_bytes(z.states, z.actions, z.entries);
  return z;
}

BaselineResult solve_exhaustive(const Model& model, const BaselineOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::uint64_t M = macro_action_count(model);
  BaselineSize size = exhaustive_size(model);
  const Schedule& sc = model.schedule;
  const std::uint32_t S = model.num_states(), L = sc.period();
  const double g = model.discount;
  if (model.has_mask()) {
    // The sequences depend on the state and the mask: counted before anything is built, until
    // the budget or the macro-action limit is passed (then the counts are lower bounds).
    size.actions = size.entries = 0;
    bool over = false;
    for (std::uint32_t s = 0; s < S && !over; ++s) {
      std::uint64_t own = 0;
      for_each_macro(model, s, [&](const std::vector<std::uint32_t>&, double, const std::vector<Branch>& end) {
        size.actions = add_sat(size.actions, 1), size.entries = add_sat(size.entries, end.size());
        size.bytes = mdp_bytes(S, size.actions, size.entries);
        over = ++own > kMaxActions || size.bytes > options.limits.memory_bytes();
        return !over;
      });
      if (own > kMaxActions)
        throw ResourceError(fmt::format("exhaustive: state {} has more than {} macro-actions", model.states[s], kMaxActions));
    }
    check_budget("exhaustive", size, options, over ? "states (at least)" : "states");
  } else {
    if (M > kMaxActions)
      throw ResourceError(fmt::format("exhaustive: {} macro-actions exceed the limit of {}", M, kMaxActions));
    check_budget("exhaustive", size, options, fmt::format("states x {} macro-actions", M));
  }

  TransitionBuilder b;
  std::vector<double> reward;
  reward.reserve(size.actions);
  std::vector<double> dist(S, 0.0);
  std::vector<std::uint32_t> support;
  for (std::uint32_t s = 0; s < S; ++s) {
    for_each_macro(model, s, [&](const std::vector<std::uint32_t>&, double r, const std::vector<Branch>& end) {
      support.clear();
      for (const Branch& e : end) {  // by state: at phase 0 every factor is free again
        if (dist[e.s] == 0.0) support.push_back(e.s);
        dist[e.s] += e.p;
      }
      std::sort(support.begin(), support.end());
      for (std::uint32_t u : support) b.add_entry(u, dist[u]), dist[u] = 0.0;
      b.end_row();
      reward.push_back(r);
      return true;
    });
    b.end_state();
  }
  const TransitionMatrix macro = b.finish();

  const StandardPiResult pi = solve_standard_pi(macro, reward, std::pow(g, L), {options.limits});

  BaselineResult res;
  res.method = "exhaustive";
  res.outcome = pi.outcome;  // the macro MDP's values are exact open-loop values: no evaluation
  res.solved = {S, macro.num_rows(), macro.nnz(), macro.bytes() + reward.size() * 8};
  res.values = pi.values;
  for (std::uint32_t s = 0; s < S; ++s) res.objective += model.initial[s] * pi.values[s];

  // Closed-loop projection (see the header comment); conflicts make it inexact.
  const TableLayout layout(sc, S);
  res.policy = layout.initial_policy();
  std::vector<std::vector<char>> set(L);
  for (std::uint32_t t = 0; t < L; ++t) set[t].assign(res.policy.actions[t].size(), 0);
  bool exact = true;
  nlohmann::json macro_policy = nlohmann::json::array();
  std::vector<Branch> here, there;
  std::vector<std::uint32_t> acts;
  std::vector<std::uint32_t> seq;
  for (std::uint32_t s0 = 0; s0 < S; ++s0) {
    std::uint32_t k = 0;  // the chosen row's sequence, enumerated again (not held for every row)
    for_each_macro(model, s0, [&](const std::vector<std::uint32_t>& q, double, const std::vector<Branch>&) {
      if (k++ != pi.choice[s0]) return true;
      seq = q;
      return false;
    });
    macro_policy.push_back(seq);
    here = {{s0, 0, 1.0}};
    for (std::uint32_t t = 0; t < L && !here.empty(); ++t) {
      double unused = 0.0;
      execute_step(model, t, 1.0, here, seq[t], acts, unused, there);
      for (std::size_t i = 0; i < here.size(); ++i) {
        const std::uint64_t e = std::uint64_t{here[i].s} * sc.fixed_count(t) + sc.fixed_part(t, here[i].prev);
        if (!set[t][e]) set[t][e] = 1, res.policy.actions[t][e] = acts[i];
        else if (res.policy.actions[t][e] != acts[i]) exact = false;
      }
      std::swap(here, there);
    }
  }
  layout.make_available(model, res.policy);  // the entries no trace decides
  res.policy_exact = exact;
  res.extra["macro_actions"] = model.has_mask() ? size.actions : M;
  res.extra["macro_policy"] = std::move(macro_policy);
  res.extra["policy_exact"] = exact;
  if (!exact) {
    BaselineResult closed;
    closed.policy = res.policy;
    Outcome projection;  // nothing was solved for it: the evaluation's outcome is all there is
    projection.status = Status::converged;
    evaluate_into(model, options, projection, closed);
    res.extra["policy_objective"] = closed.objective;
    if (closed.outcome.status == Status::interrupted) res.outcome.status = Status::interrupted;
  }
  res.outcome.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace apsolve
