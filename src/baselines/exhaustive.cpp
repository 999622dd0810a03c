// The exhaustive baseline of Section 3: every open-loop c-persistent action sequence over one
// period is a macro-action (prod_k n_k^(L/c_k) of them: factor k takes L/c_k values, one per
// block of c_k steps). The macro MDP has the model's states, the L-step transition and
// discounted reward of each sequence (sparse forward propagation through P), discount
// gamma^L; its value is exactly the value of executing the chosen sequences open-loop.
//
// Output policy: the macro policy (per state, its L actions) goes to extra["macro_policy"].
// `policy` is its closed-loop projection: tracing each state's sequence through every
// reachable (t, s_t, fixed part) node and setting pi_t there. When no two traces disagree
// (always on deterministic models) it executes exactly the same actions, policy_exact is true
// and the objective is its value; otherwise policy_exact is false and the projection's own
// exact value is reported as extra["policy_objective"].
#include <algorithm>
#include <chrono>
#include <cmath>

#include "baselines/common.hpp"

namespace apsolve {

using namespace baseline_detail;

namespace {

// The L actions of macro-action m; digits ordered factor-major, then block.
void decode_macro(const Schedule& sc, std::uint64_t m, std::vector<std::uint32_t>& seq) {
  const std::uint32_t L = sc.period(), K = sc.num_factors();
  std::vector<std::vector<std::uint32_t>> block(K);
  for (std::uint32_t k = K; k-- > 0;) {
    block[k].resize(L / sc.persistence()[k]);
    for (std::size_t j = block[k].size(); j-- > 0;)
      block[k][j] = static_cast<std::uint32_t>(m % sc.sizes()[k]), m /= sc.sizes()[k];
  }
  std::vector<std::uint32_t> digits(K);
  seq.resize(L);
  for (std::uint32_t t = 0; t < L; ++t) {
    for (std::uint32_t k = 0; k < K; ++k) digits[k] = block[k][t / sc.persistence()[k]];
    seq[t] = sc.encode(digits);
  }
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
  const BaselineSize size = exhaustive_size(model);
  if (M > kMaxActions)
    throw ResourceError(fmt::format("exhaustive: {} macro-actions exceed the limit of {}", M, kMaxActions));
  check_budget("exhaustive", size, options, fmt::format("states x {} macro-actions", M));

  const Schedule& sc = model.schedule;
  const TransitionMatrix& P = model.transitions;
  const std::uint32_t S = model.num_states(), L = sc.period();
  const double g = model.discount;
  std::vector<std::vector<std::uint32_t>> seqs(M);
  for (std::uint64_t m = 0; m < M; ++m) decode_macro(sc, m, seqs[m]);

  TransitionBuilder b;
  std::vector<double> reward;
  reward.reserve(size.actions);
  std::vector<double> dist(S, 0.0), next(S, 0.0);
  std::vector<std::uint32_t> support, next_support;
  for (std::uint32_t s = 0; s < S; ++s) {
    for (std::uint64_t m = 0; m < M; ++m) {
      support.assign(1, s);
      dist[s] = 1.0;
      double r = 0.0, disc = 1.0;
      for (std::uint32_t t = 0; t < L; ++t) {
        next_support.clear();
        for (std::uint32_t u : support) {
          const std::uint64_t row = model.row(u, seqs[m][t]);
          r += disc * dist[u] * model.reward[row];
          for (std::uint64_t j = P.row_start()[row]; j < P.row_start()[row + 1]; ++j) {
            if (P.value()[j] <= 0) continue;
            if (next[P.column()[j]] == 0.0) next_support.push_back(P.column()[j]);
            next[P.column()[j]] += dist[u] * P.value()[j];
          }
          dist[u] = 0.0;
        }
        std::swap(dist, next);
        std::swap(support, next_support);
        disc *= g;
      }
      std::sort(support.begin(), support.end());
      for (std::uint32_t u : support) b.add_entry(u, dist[u]), dist[u] = 0.0;
      b.end_row();
      reward.push_back(r);
    }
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
  res.policy = TableLayout(sc, S).initial_policy();
  std::vector<std::vector<char>> set(L);
  for (std::uint32_t t = 0; t < L; ++t) set[t].assign(res.policy.actions[t].size(), 0);
  bool exact = true;
  nlohmann::json macro_policy = nlohmann::json::array();
  for (std::uint32_t s0 = 0; s0 < S; ++s0) {
    const auto& seq = seqs[pi.choice[s0]];
    macro_policy.push_back(seq);
    std::vector<std::uint32_t> here{s0}, there;
    for (std::uint32_t t = 0; t < L && !here.empty(); ++t) {
      const std::uint32_t x = t == 0 ? 0 : sc.fixed_part(t, seq[t - 1]);
      there.clear();
      for (std::uint32_t s : here) {
        const std::uint64_t e = std::uint64_t{s} * sc.fixed_count(t) + x;
        if (!set[t][e]) set[t][e] = 1, res.policy.actions[t][e] = seq[t];
        else if (res.policy.actions[t][e] != seq[t]) exact = false;
        const std::uint64_t row = model.row(s, seq[t]);
        for (std::uint64_t j = P.row_start()[row]; j < P.row_start()[row + 1]; ++j)
          if (P.value()[j] > 0) there.push_back(P.column()[j]);
      }
      std::sort(there.begin(), there.end());
      there.erase(std::unique(there.begin(), there.end()), there.end());
      std::swap(here, there);
    }
  }
  res.policy_exact = exact;
  res.extra["macro_actions"] = M;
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
