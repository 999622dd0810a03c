#include "property_reference.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ref {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The augmented MDP: node (t, s, prev) = (t * S + s) * A + prev; a node's actions are the
// distinct executed actions Gamma_{t,prev}(q) over all proposals q (under a mask the available
// ones of Digits::executed: q itself where no proposal keeps prev's digits on an available
// pair); the successor of (node, a) on s' is (t + 1 mod L, s', a).
struct Augmented {
  const apsolve::Model& m;
  Digits d;
  std::uint32_t S, A, L;
  std::vector<std::vector<std::uint32_t>> actions;  // per node
  explicit Augmented(const apsolve::Model& model) : m(model), d(model), S(model.num_states()) {
    A = d.A, L = d.L;
    actions.resize(nodes());
    for (std::uint64_t v = 0; v < nodes(); ++v)
      for (std::uint32_t q = 0; q < A; ++q) {
        const std::uint32_t a = d.executed(phase(v), state(v), prev(v), q);
        if (!d.is_available(state(v), a)) continue;
        if (std::find(actions[v].begin(), actions[v].end(), a) == actions[v].end()) actions[v].push_back(a);
      }
  }
  std::uint64_t nodes() const { return std::uint64_t{L} * S * A; }
  std::uint32_t phase(std::uint64_t v) const { return static_cast<std::uint32_t>(v / A / S); }
  std::uint32_t state(std::uint64_t v) const { return static_cast<std::uint32_t>(v / A % S); }
  std::uint32_t prev(std::uint64_t v) const { return static_cast<std::uint32_t>(v % A); }
  std::uint64_t node0(std::uint32_t s) const { return std::uint64_t{s} * A; }
  // Calls f(successor node, probability) for the positive entries of (v, a).
  template <class F>
  void successors(std::uint64_t v, std::uint32_t a, F&& f) const {
    const auto& P = m.transitions;
    const std::uint64_t r = std::uint64_t{state(v)} * A + a;
    const std::uint32_t u = (phase(v) + 1) % L;
    for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j)
      if (P.value()[j] > 0) f((std::uint64_t{u} * S + P.column()[j]) * A + a, P.value()[j]);
  }
  double reward(std::uint64_t v, std::uint32_t a) const { return m.reward[std::uint64_t{state(v)} * A + a]; }
};

// Nodes of `allowed` from which some action (forall: every action) reaches `set` with
// positive probability, added until nothing changes; `witness` gets the adding action.
std::vector<char> closure(const Augmented& g, std::vector<char> set, const std::vector<char>& allowed,
                          bool forall, const std::vector<char>* usable_in = nullptr,
                          std::vector<std::uint32_t>* witness = nullptr) {
  for (bool changed = true; changed;) {
    changed = false;
    for (std::uint64_t v = 0; v < g.nodes(); ++v) {
      if (set[v] || !allowed[v]) continue;
      bool any = false, all = true;
      for (std::uint32_t a : g.actions[v]) {
        bool hits = false, inside = true;
        g.successors(v, a, [&](std::uint64_t w, double) {
          hits = hits || set[w];
          if (usable_in) inside = inside && (*usable_in)[w];
        });
        const bool ok = hits && inside;
        if (ok && !any && witness) (*witness)[v] = a;
        any = any || ok, all = all && hits;
      }
      if (forall ? all : any) set[v] = 1, changed = true;
    }
  }
  return set;
}

// Exact value of the chain the policy induces: x = b + P x on `unknown` nodes, x = fixed
// elsewhere. Nodes of `unknown` that cannot reach a node with fixed value != 0 get 0
// (probabilities) or must not exist (rewards, where the chain must leave `unknown`).
std::vector<double> evaluate(const Augmented& g, const std::vector<std::uint32_t>& policy,
                             const std::vector<char>& unknown, const std::vector<double>& fixed,
                             bool reward) {
  const std::uint64_t N = g.nodes();
  std::vector<char> live(N, 0);  // unknown nodes whose value is determined by the system
  for (std::uint64_t v = 0; v < N; ++v) live[v] = !unknown[v] && fixed[v] != 0.0;
  if (reward) {
    for (std::uint64_t v = 0; v < N; ++v) live[v] = !unknown[v];
  }
  for (bool changed = true; changed;) {
    changed = false;
    for (std::uint64_t v = 0; v < N; ++v) {
      if (live[v] || !unknown[v]) continue;
      bool hits = false;
      g.successors(v, policy[v], [&](std::uint64_t w, double) { hits = hits || live[w]; });
      if (hits) live[v] = 1, changed = true;
    }
  }
  std::vector<std::int64_t> index(N, -1);
  std::int64_t n = 0;
  for (std::uint64_t v = 0; v < N; ++v)
    if (unknown[v] && live[v]) index[v] = n++;
    else if (unknown[v] && reward) throw std::runtime_error("reference: improper policy in the finite region");
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(n, n);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  for (std::uint64_t v = 0; v < N; ++v) {
    if (index[v] < 0) continue;
    if (reward) b[index[v]] += g.reward(v, policy[v]);
    g.successors(v, policy[v], [&](std::uint64_t w, double p) {
      if (index[w] >= 0) M(index[v], index[w]) -= p;
      else if (!unknown[w]) b[index[v]] += p * fixed[w];
    });
  }
  const Eigen::VectorXd x = M.fullPivLu().solve(b);
  std::vector<double> out = fixed;
  for (std::uint64_t v = 0; v < N; ++v)
    if (unknown[v]) out[v] = index[v] >= 0 ? x[index[v]] : 0.0;
  return out;
}

// Policy iteration on `unknown` nodes with actions restricted to `usable` successors (null:
// all), from `policy`; switches only on a gain above the tie margin.
PropertyValues policy_iteration(const Augmented& g, std::vector<std::uint32_t> policy,
                                const std::vector<char>& unknown, const std::vector<double>& fixed,
                                bool reward, bool maximise, const std::vector<char>* usable) {
  PropertyValues out;
  std::vector<double> x;
  for (;;) {
    x = evaluate(g, policy, unknown, fixed, reward);
    ++out.iterations;
    bool changed = false;
    for (std::uint64_t v = 0; v < g.nodes(); ++v) {
      if (!unknown[v]) continue;
      const double margin = 1e-12 * (1.0 + std::abs(x[v]));
      double best = x[v];
      for (std::uint32_t a : g.actions[v]) {
        bool inside = true;
        double q = reward ? g.reward(v, a) : 0.0;
        g.successors(v, a, [&](std::uint64_t w, double p) {
          q += p * x[w];
          if (usable) inside = inside && (*usable)[w];
        });
        if (!inside) continue;
        if (maximise ? q > best + margin : q < best - margin) policy[v] = a, best = q, changed = true;
      }
    }
    if (!changed || out.iterations > 500) break;
  }
  for (std::uint32_t s = 0; s < g.S; ++s) out.values.push_back(x[g.node0(s)]);
  return out;
}

std::vector<char> node_mask(const Augmented& g, const std::vector<char>& states) {
  std::vector<char> m(g.nodes());
  for (std::uint64_t v = 0; v < g.nodes(); ++v) m[v] = states[g.state(v)];
  return m;
}

// Pmax(hold U goal) = 1: greatest U such that goal is reachable within U by actions staying in U.
std::vector<char> prob1_max(const Augmented& g, const std::vector<char>& goal,
                            const std::vector<char>& hold, std::vector<std::uint32_t>& witness) {
  std::vector<char> U = closure(g, goal, hold, false);
  for (;;) {
    std::vector<char> allowed(g.nodes());
    for (std::uint64_t v = 0; v < g.nodes(); ++v) allowed[v] = hold[v] && U[v];
    std::vector<char> R = closure(g, goal, allowed, false, &U, &witness);
    if (R == U) return U;
    U = std::move(R);
  }
}

}  // namespace

PropertyValues reach_probability(const apsolve::Model& m, const std::vector<char>& hold_states,
                                 const std::vector<char>& goal_states, bool maximise) {
  const Augmented g(m);
  const std::vector<char> goal = node_mask(g, goal_states);
  std::vector<char> hold = node_mask(g, hold_states);
  for (std::uint64_t v = 0; v < g.nodes(); ++v) hold[v] = hold[v] && !goal[v];
  const std::vector<char> positive = closure(g, goal, hold, !maximise);
  std::vector<char> unknown(g.nodes());
  std::vector<double> fixed(g.nodes(), 0.0);
  for (std::uint64_t v = 0; v < g.nodes(); ++v) {
    unknown[v] = hold[v] && positive[v];
    fixed[v] = goal[v] ? 1.0 : 0.0;
  }
  std::vector<std::uint32_t> policy(g.nodes());
  for (std::uint64_t v = 0; v < g.nodes(); ++v) policy[v] = g.actions[v][0];
  return policy_iteration(g, policy, unknown, fixed, false, maximise, nullptr);
}

PropertyValues reach_reward(const apsolve::Model& m, const std::vector<char>& goal_states, bool maximise) {
  const Augmented g(m);
  const std::uint64_t N = g.nodes();
  const std::vector<char> goal = node_mask(g, goal_states);
  std::vector<char> hold(N), finite(N);
  for (std::uint64_t v = 0; v < N; ++v) hold[v] = !goal[v];
  std::vector<std::uint32_t> policy(N);
  for (std::uint64_t v = 0; v < N; ++v) policy[v] = g.actions[v][0];
  if (maximise) {  // finite where every policy reaches goal almost surely
    const std::vector<char> positive = closure(g, goal, hold, true);
    std::vector<char> zero(N);
    for (std::uint64_t v = 0; v < N; ++v) zero[v] = !positive[v];
    const std::vector<char> fails = closure(g, zero, hold, false);
    for (std::uint64_t v = 0; v < N; ++v) finite[v] = !fails[v];
  } else {  // finite where some policy does; start from that policy (it is proper)
    finite = prob1_max(g, goal, hold, policy);
  }
  std::vector<char> unknown(N);
  std::vector<double> fixed(N, 0.0);
  for (std::uint64_t v = 0; v < N; ++v) {
    unknown[v] = finite[v] && !goal[v];
    fixed[v] = finite[v] ? 0.0 : kInf;
  }
  return policy_iteration(g, policy, unknown, fixed, true, maximise, &finite);
}

PropertyValues bounded(const apsolve::Model& m, const std::vector<char>& hold_states,
                       const std::vector<char>& goal_states, std::uint32_t k, bool reward, bool maximise) {
  const Augmented g(m);
  const std::uint64_t N = g.nodes();
  std::vector<double> next(N), cur(N);
  for (std::uint64_t v = 0; v < N; ++v) next[v] = !reward && goal_states[g.state(v)] ? 1.0 : 0.0;
  for (std::uint32_t i = k; i-- > 0;) {
    for (std::uint64_t v = 0; v < N; ++v) {
      const std::uint32_t s = g.state(v);
      if (!reward && (goal_states[s] || !hold_states[s])) { cur[v] = goal_states[s] ? 1.0 : 0.0; continue; }
      double best = maximise ? -kInf : kInf;
      for (std::uint32_t a : g.actions[v]) {
        double q = reward ? g.reward(v, a) : 0.0;
        g.successors(v, a, [&](std::uint64_t w, double p) { q += p * next[w]; });
        best = maximise ? std::max(best, q) : std::min(best, q);
      }
      cur[v] = best;
    }
    std::swap(cur, next);
  }
  PropertyValues out;
  for (std::uint32_t s = 0; s < g.S; ++s) out.values.push_back(next[g.node0(s)]);
  out.iterations = k;
  return out;
}

std::vector<double> policy_reach_probability(const apsolve::Model& m, const apsolve::PeriodicPolicy& pi,
                                             const std::vector<char>& hold_states,
                                             const std::vector<char>& goal_states) {
  const Augmented g(m);
  std::vector<std::uint32_t> chosen(g.nodes());
  std::vector<char> unknown(g.nodes());
  std::vector<double> fixed(g.nodes(), 0.0);
  for (std::uint64_t v = 0; v < g.nodes(); ++v) {
    const std::uint32_t t = g.phase(v), s = g.state(v);
    chosen[v] = pi.actions[t][std::uint64_t{s} * g.d.fixed_count(t) + g.d.fixed_index(t, g.prev(v))];
    unknown[v] = hold_states[s] && !goal_states[s];
    fixed[v] = goal_states[s] ? 1.0 : 0.0;
  }
  const std::vector<double> x = evaluate(g, chosen, unknown, fixed, false);
  std::vector<double> out;
  for (std::uint32_t s = 0; s < g.S; ++s) out.push_back(x[g.node0(s)]);
  return out;
}

}  // namespace ref
