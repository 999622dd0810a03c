#include "property_reference.hpp"

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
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

// `set` and the nodes of `within` from which the policy's chain reaches it with positive probability.
std::vector<char> reaching(const Augmented& g, const std::vector<std::uint32_t>& policy, std::vector<char> set,
                           const std::vector<char>& within) {
  for (bool changed = true; changed;) {
    changed = false;
    for (std::uint64_t v = 0; v < g.nodes(); ++v) {
      if (set[v] || !within[v]) continue;
      bool hits = false;
      g.successors(v, policy[v], [&](std::uint64_t w, double) { hits = hits || set[w]; });
      if (hits) set[v] = 1, changed = true;
    }
  }
  return set;
}

// Exact value of the chain the policy induces: x = b + P x on `unknown` nodes, x = fixed
// elsewhere. Nodes of `unknown` that cannot reach a node with fixed value != 0 get 0
// (probabilities) or must not exist (rewards, where the chain must leave `unknown`).
// The system is solved by state elimination in the Grassmann-Taksar-Heyman way: a node's
// outflow is the sum of its (non-negative) off-diagonal entries and exits, never 1 - p_vv, so
// no step subtracts and each value keeps its relative accuracy however small the exit
// probabilities (1e-12 rows make I - P condition 1e12; an LU solve loses 4 digits there).
std::vector<double> evaluate(const Augmented& g, const std::vector<std::uint32_t>& policy,
                             const std::vector<char>& unknown, const std::vector<double>& fixed,
                             bool reward) {
  const std::uint64_t N = g.nodes();
  std::vector<char> live(N, 0);  // unknown nodes whose value is determined by the system
  for (std::uint64_t v = 0; v < N; ++v) live[v] = !unknown[v] && (reward || fixed[v] != 0.0);
  live = reaching(g, policy, std::move(live), unknown);
  std::vector<std::int64_t> index(N, -1);
  std::vector<std::uint64_t> node;
  for (std::uint64_t v = 0; v < N; ++v)
    if (unknown[v] && live[v]) index[v] = static_cast<std::int64_t>(node.size()), node.push_back(v);
    else if (unknown[v] && reward) throw std::runtime_error("reference: improper policy in the finite region");
  const std::size_t n = node.size();
  // a(i, j), j != i: the mass from i to unknown j; exit(i): to fixed nodes; c(i): what the
  // exits and the reward contribute. Accumulated in the same order, so c <= exit holds in
  // floating point where fixed values are at most 1 (and then no value exceeds 1).
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  std::vector<double> exit(n, 0.0), c(n, 0.0), q(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    if (reward) c[i] = g.reward(node[i], policy[node[i]]);
    g.successors(node[i], policy[node[i]], [&](std::uint64_t w, double p) {
      if (index[w] >= 0) {
        if (static_cast<std::size_t>(index[w]) != i) a(i, index[w]) += p;
      } else {  // a fixed node, or an unknown one of value 0 (it cannot reach a live node)
        exit[i] += p, c[i] += unknown[w] ? 0.0 : p * fixed[w];
      }
    });
  }
  // Eliminate k = n-1 .. 0 into the nodes below it; a self-loop an elimination makes is
  // dropped (it only rescales the row), so each outflow q(k) is a sum of positive terms.
  std::vector<std::size_t> cols, rows;
  for (std::size_t k = n; k-- > 0;) {
    cols.clear(), rows.clear();
    double out = 0.0;
    for (std::size_t j = 0; j < k; ++j)
      if (a(k, j) != 0.0) cols.push_back(j), out += a(k, j);
    q[k] = out + exit[k];
    if (!(q[k] > 0.0)) throw std::logic_error("reference: a live node without outflow");
    for (std::size_t i = 0; i < k; ++i)
      if (a(i, k) != 0.0) rows.push_back(i);
    for (std::size_t i : rows) {
      const double f = a(i, k) / q[k];
      a(i, k) = 0.0;
      for (std::size_t j : cols)
        if (j != i) a(i, j) += f * a(k, j);
      exit[i] += f * exit[k], c[i] += f * c[k];
    }
  }
  std::vector<double> x(n);
  for (std::size_t k = 0; k < n; ++k) {  // back substitution, the same order of summation as q(k)
    double num = 0.0;
    for (std::size_t j = 0; j < k; ++j)
      if (a(k, j) != 0.0) num += a(k, j) * x[j];
    x[k] = (num + c[k]) / q[k];
  }
  std::vector<double> out = fixed;
  for (std::uint64_t v = 0; v < N; ++v)
    if (unknown[v]) out[v] = index[v] >= 0 ? x[index[v]] : 0.0;
  return out;
}

// Policy iteration on `unknown` nodes with actions restricted to `usable` successors (null:
// all), from `policy`. The gain of an action is sum_w p_w (x_w - x_v) (+ its reward), the
// self-loop left out, so a 1e-12 step towards a better value is seen; it switches only where
// the gain is above the rounding of that sum (values good to a few ulps: 1e-15 of its terms'
// size, about 4 ulps of each). Not coarser: behind 1e-12 exits values of
// 1e12 differ by gains of 0.01 between actions, each worth 1e10 (seed 2, random #2731: at
// 1e-14, 0.02 there, it stopped 2.3e-3 below the optimum, 9.8985642285113e11 by 60-digit
// policy iteration on the normalised rows).
// `nodes` (if given) gets the values of every node, not only phase 0's.
PropertyValues policy_iteration(const Augmented& g, std::vector<std::uint32_t> policy,
                                const std::vector<char>& unknown, const std::vector<double>& fixed,
                                bool reward, bool maximise, const std::vector<char>* usable,
                                std::vector<double>* nodes = nullptr) {
  PropertyValues out;
  std::vector<double> x;
  for (;;) {
    x = evaluate(g, policy, unknown, fixed, reward);
    ++out.iterations;
    bool changed = false;
    for (std::uint64_t v = 0; v < g.nodes(); ++v) {
      if (!unknown[v]) continue;
      long double best = 0.0;  // the gain of the current action, which is 0
      for (std::uint32_t a : g.actions[v]) {
        if (a == policy[v]) continue;
        bool inside = true;
        long double gain = reward ? g.reward(v, a) : 0.0, size = gain;
        g.successors(v, a, [&](std::uint64_t w, double p) {
          if (usable) inside = inside && (*usable)[w];
          if (w != v) gain += p * (static_cast<long double>(x[w]) - x[v]), size += p * (std::abs(x[w]) + std::abs(x[v]));
        });
        if (!inside) continue;
        const long double margin = 1e-15L * size;
        if (maximise ? gain > best + margin : gain < best - margin) policy[v] = a, best = gain, changed = true;
      }
    }
    if (!changed) break;
    if (out.iterations >= 1000) throw std::runtime_error("reference: policy iteration did not settle");
  }
  for (std::uint32_t s = 0; s < g.S; ++s) out.values.push_back(x[g.node0(s)]);
  if (nodes) *nodes = std::move(x);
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

// Pmin(hold U goal) = 1: no policy reaches, through hold, a node where some policy avoids
// goal for ever (Pmin = 0: outside the nodes from which every action reaches goal).
std::vector<char> prob1_min(const Augmented& g, const std::vector<char>& goal, const std::vector<char>& hold) {
  const std::vector<char> positive = closure(g, goal, hold, true);
  std::vector<char> zero(g.nodes());
  for (std::uint64_t v = 0; v < g.nodes(); ++v) zero[v] = !positive[v];
  std::vector<char> fails = closure(g, zero, hold, false);
  for (char& f : fails) f = !f;
  return fails;
}

// The nodes of (hold U goal): goal, hold without goal, and where the probability is positive
// (Pmax > 0: some policy; Pmin > 0: every policy), from the graph alone.
struct Until {
  std::vector<char> goal, hold, positive;
};
Until until(const Augmented& g, const std::vector<char>& hold_states, const std::vector<char>& goal_states,
            bool maximise) {
  Until u{node_mask(g, goal_states), node_mask(g, hold_states), {}};
  for (std::uint64_t v = 0; v < g.nodes(); ++v) u.hold[v] = u.hold[v] && !u.goal[v];
  u.positive = closure(g, u.goal, u.hold, !maximise);
  return u;
}

}  // namespace

// The probability-0 and probability-1 nodes come from the graph alone (Pmax > 0, Pmin > 0:
// closures; Pmax = 1, Pmin = 1: the nested fixed points), so a 1e-12 path counts exactly.
// What is left has values strictly inside (0, 1): policy iteration with exact evaluation.
PropertyValues reach_probability(const apsolve::Model& m, const std::vector<char>& hold_states,
                                 const std::vector<char>& goal_states, bool maximise) {
  const Augmented g(m);
  const std::uint64_t N = g.nodes();
  const auto [goal, hold, positive] = until(g, hold_states, goal_states, maximise);
  std::vector<std::uint32_t> policy(N);
  for (std::uint64_t v = 0; v < N; ++v) policy[v] = g.actions[v][0];
  const std::vector<char> one = maximise ? prob1_max(g, goal, hold, policy) : prob1_min(g, goal, hold);
  std::vector<char> unknown(N);
  std::vector<double> fixed(N, 0.0);
  for (std::uint64_t v = 0; v < N; ++v) {
    unknown[v] = hold[v] && positive[v] && !one[v];
    fixed[v] = one[v] ? 1.0 : 0.0;  // goal nodes are in `one`
  }
  return policy_iteration(g, policy, unknown, fixed, false, maximise, nullptr);
}

// Every node of U (in hold, not goal, Pmin > 0) entered the closure `positive` through actions
// that all reach a node entered earlier (goal first), so every policy leaves U within |U| steps
// with probability at least (its least entry)^|U|: the maximal expected steps are finite, and
// policy iteration on unit rewards (a copy of the model) finds them.
double pmin_steps(const apsolve::Model& m, const std::vector<char>& hold_states, const std::vector<char>& goal_states) {
  apsolve::Model unit = m;
  for (double& r : unit.reward) r = 1.0;
  const Augmented g(unit);
  const std::uint64_t N = g.nodes();
  const Until u = until(g, hold_states, goal_states, false);
  std::vector<char> unknown(N);
  for (std::uint64_t v = 0; v < N; ++v) unknown[v] = u.hold[v] && u.positive[v];
  std::vector<std::uint32_t> policy(N);
  for (std::uint64_t v = 0; v < N; ++v) policy[v] = g.actions[v][0];
  std::vector<double> steps;
  policy_iteration(g, policy, unknown, std::vector<double>(N, 0.0), true, true, nullptr, &steps);
  return *std::max_element(steps.begin(), steps.end());
}

// Finite exactly where goal is reached almost surely (every policy: Rmax; some policy: Rmin,
// which starts from that proper policy; strict improvements keep it proper).
PropertyValues reach_reward(const apsolve::Model& m, const std::vector<char>& goal_states, bool maximise) {
  const Augmented g(m);
  const std::uint64_t N = g.nodes();
  const std::vector<char> goal = node_mask(g, goal_states);
  std::vector<char> hold(N);
  for (std::uint64_t v = 0; v < N; ++v) hold[v] = !goal[v];
  std::vector<std::uint32_t> policy(N);
  for (std::uint64_t v = 0; v < N; ++v) policy[v] = g.actions[v][0];
  const std::vector<char> finite = maximise ? prob1_min(g, goal, hold) : prob1_max(g, goal, hold, policy);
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

namespace {
// The action a library policy executes at each node of the augmented MDP (Eq. 4 by digits).
std::vector<std::uint32_t> executed_policy(const Augmented& g, const apsolve::PeriodicPolicy& pi) {
  std::vector<std::uint32_t> chosen(g.nodes());
  for (std::uint64_t v = 0; v < g.nodes(); ++v) {
    const std::uint32_t t = g.phase(v);
    chosen[v] = pi.actions[t][std::uint64_t{g.state(v)} * g.d.fixed_count(t) + g.d.fixed_index(t, g.prev(v))];
  }
  return chosen;
}
}  // namespace

namespace {
// The policy's chain, one step costing 1, until it leaves the nodes undecided(g) marks (the
// others are worth 0): the largest expected steps, +infinity where the chain may stay among
// them for ever.
template <class Undecided>
double steps_until(const apsolve::Model& m, const apsolve::PeriodicPolicy& pi, Undecided&& undecided) {
  apsolve::Model unit = m;
  for (double& r : unit.reward) r = 1.0;
  const Augmented g(unit);
  const std::uint64_t N = g.nodes();
  const std::vector<char> unknown = undecided(g);
  std::vector<char> done(N);
  for (std::uint64_t v = 0; v < N; ++v) done[v] = !unknown[v];
  const std::vector<std::uint32_t> chosen = executed_policy(g, pi);
  // Almost surely done from every undecided node iff each reaches `done` (a finite chain).
  const std::vector<char> leaves = reaching(g, chosen, done, unknown);
  if (std::find(leaves.begin(), leaves.end(), 0) != leaves.end()) return kInf;
  const std::vector<double> steps = evaluate(g, chosen, unknown, std::vector<double>(N, 0.0), true);
  return *std::max_element(steps.begin(), steps.end());
}
}  // namespace

// Undecided: in hold, not goal, Pmax strictly between 0 and 1 (all from the graph).
double policy_steps(const apsolve::Model& m, const apsolve::PeriodicPolicy& pi, const std::vector<char>& hold_states,
                    const std::vector<char>& goal_states) {
  return steps_until(m, pi, [&](const Augmented& g) {
    const Until u = until(g, hold_states, goal_states, true);
    std::vector<std::uint32_t> witness(g.nodes(), 0);
    const std::vector<char> one = prob1_max(g, u.goal, u.hold, witness);
    std::vector<char> unknown(g.nodes());
    for (std::uint64_t v = 0; v < g.nodes(); ++v) unknown[v] = u.hold[v] && u.positive[v] && !one[v];
    return unknown;
  });
}

// Undecided: not goal, finite Rmin [F] (the goal almost surely under some policy).
double policy_reward_steps(const apsolve::Model& m, const apsolve::PeriodicPolicy& pi,
                           const std::vector<char>& goal_states) {
  return steps_until(m, pi, [&](const Augmented& g) {
    const std::vector<char> goal = node_mask(g, goal_states);
    std::vector<char> hold(g.nodes());
    for (std::uint64_t v = 0; v < g.nodes(); ++v) hold[v] = !goal[v];
    std::vector<std::uint32_t> witness(g.nodes(), 0);
    std::vector<char> unknown = prob1_max(g, goal, hold, witness);
    for (std::uint64_t v = 0; v < g.nodes(); ++v) unknown[v] = unknown[v] && hold[v];
    return unknown;
  });
}

std::vector<double> policy_reach_probability(const apsolve::Model& m, const apsolve::PeriodicPolicy& pi,
                                             const std::vector<char>& hold_states,
                                             const std::vector<char>& goal_states) {
  const Augmented g(m);
  const std::vector<std::uint32_t> chosen = executed_policy(g, pi);
  std::vector<char> unknown(g.nodes());
  std::vector<double> fixed(g.nodes(), 0.0);
  for (std::uint64_t v = 0; v < g.nodes(); ++v) {
    const std::uint32_t s = g.state(v);
    unknown[v] = hold_states[s] && !goal_states[s];
    fixed[v] = goal_states[s] ? 1.0 : 0.0;
  }
  const std::vector<double> x = evaluate(g, chosen, unknown, fixed, false);
  std::vector<double> out;
  for (std::uint32_t s = 0; s < g.S; ++s) out.push_back(x[g.node0(s)]);
  return out;
}

namespace {

// The gain g and bias h of the chain `policy` induces on the nodes `node` (indices into the
// augmented MDP; `index` maps back): (I - P) g = 0 and g + (I - P) h = r, with h = 0 at the
// lowest node of each recurrent class in place of that node's gain equation (there it is
// implied: a class's stationary distribution sums its gain equations to 0), which makes the
// 2n x 2n system nonsingular (Puterman, Markov Decision Processes, 9.2); one dense LU.
void gain_and_bias(const Augmented& g, const std::vector<std::uint64_t>& node, const std::vector<std::int64_t>& index,
                   const std::vector<std::uint32_t>& policy, double sign, std::vector<double>& gain,
                   std::vector<double>& bias) {
  const std::size_t n = node.size();
  std::vector<std::vector<std::size_t>> succ(n);
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  Eigen::VectorXd r(static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) {
    r(static_cast<Eigen::Index>(i)) = sign * g.reward(node[i], policy[i]);
    g.successors(node[i], policy[i], [&](std::uint64_t w, double p) {
      const auto j = static_cast<std::size_t>(index[w]);
      P(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) += p;
      succ[i].push_back(j);
    });
  }
  // reach[i]: the nodes i reaches; i is recurrent iff every node it reaches reaches it back.
  std::vector<std::vector<char>> reach(n, std::vector<char>(n, 0));
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<std::size_t> stack{i};
    reach[i][i] = 1;
    while (!stack.empty()) {
      const std::size_t u = stack.back();
      stack.pop_back();
      for (std::size_t w : succ[u])
        if (!reach[i][w]) reach[i][w] = 1, stack.push_back(w);
    }
  }
  const auto N2 = static_cast<Eigen::Index>(2 * n);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(N2, N2);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(N2);
  for (std::size_t i = 0; i < n; ++i) {
    const auto I = static_cast<Eigen::Index>(i), H = static_cast<Eigen::Index>(n + i);
    bool recurrent = true, lowest = true;
    for (std::size_t j = 0; j < n && recurrent; ++j) recurrent = !reach[i][j] || reach[j][i];
    for (std::size_t j = 0; j < i && recurrent && lowest; ++j) lowest = !(reach[i][j] && reach[j][i]);
    if (recurrent && lowest) {
      A(I, H) = 1.0;  // h = 0 at the class's lowest node
    } else {
      A(I, I) += 1.0;
      for (std::size_t j = 0; j < n; ++j) A(I, static_cast<Eigen::Index>(j)) -= P(I, static_cast<Eigen::Index>(j));
    }
    A(H, I) = 1.0, A(H, H) += 1.0, b(H) = r(I);
    for (std::size_t j = 0; j < n; ++j) A(H, static_cast<Eigen::Index>(n + j)) -= P(I, static_cast<Eigen::Index>(j));
  }
  const Eigen::VectorXd x = A.partialPivLu().solve(b);
  if (!((A * x - b).cwiseAbs().maxCoeff() <= 1e-9 * (1.0 + b.cwiseAbs().maxCoeff())))
    throw std::runtime_error("reference: the gain and bias system is singular");
  gain.assign(x.data(), x.data() + n);
  bias.assign(x.data() + n, x.data() + 2 * n);
}

}  // namespace

PropertyValues long_run_average(const apsolve::Model& m, bool maximise) {
  const Augmented g(m);
  // The nodes reached from phase 0 under any action, numbered densely.
  std::vector<std::int64_t> index(g.nodes(), -1);
  std::vector<std::uint64_t> node;
  for (std::uint32_t s = 0; s < g.S; ++s) {
    if (index[g.node0(s)] >= 0) continue;
    index[g.node0(s)] = static_cast<std::int64_t>(node.size()), node.push_back(g.node0(s));
    for (std::size_t k = node.size() - 1; k < node.size(); ++k)
      for (std::uint32_t a : g.actions[node[k]])
        g.successors(node[k], a, [&](std::uint64_t w, double) {
          if (index[w] < 0) index[w] = static_cast<std::int64_t>(node.size()), node.push_back(w);
        });
  }
  if (node.size() > 600) throw std::runtime_error("reference: the long-run average is for small models (dense LU)");
  const std::size_t n = node.size();
  const double sign = maximise ? 1.0 : -1.0;  // min: the max of -r
  std::vector<std::uint32_t> policy(n);
  for (std::size_t i = 0; i < n; ++i) policy[i] = g.actions[node[i]][0];
  std::vector<double> gain, bias;
  PropertyValues out;
  // Multichain policy iteration: improve the gain (sum_w p_w g_w), and where no node can,
  // the bias (r + sum_w p_w h_w) among the gain-optimal actions; keep the current action on
  // ties (margin 1e-12 of the values' size), which makes it terminate.
  for (;;) {
    gain_and_bias(g, node, index, policy, sign, gain, bias);
    if (++out.iterations > 1000) throw std::runtime_error("reference: multichain policy iteration did not settle");
    double size = 1.0;
    for (std::size_t i = 0; i < n; ++i) size = std::max({size, std::abs(gain[i]), std::abs(bias[i])});
    const double margin = 1e-12 * size;
    auto expect = [&](std::size_t i, std::uint32_t a, const std::vector<double>& x) {
      double e = 0.0;
      g.successors(node[i], a, [&](std::uint64_t w, double p) { e += p * x[static_cast<std::size_t>(index[w])]; });
      return e;
    };
    bool changed = false;
    for (std::size_t i = 0; i < n; ++i) {
      double best = expect(i, policy[i], gain);
      for (std::uint32_t a : g.actions[node[i]])
        if (const double e = expect(i, a, gain); e > best + margin) best = e, policy[i] = a, changed = true;
    }
    if (changed) continue;
    for (std::size_t i = 0; i < n; ++i) {
      const double top = expect(i, policy[i], gain);
      double best = sign * g.reward(node[i], policy[i]) + expect(i, policy[i], bias);
      for (std::uint32_t a : g.actions[node[i]]) {
        if (expect(i, a, gain) < top - margin) continue;
        if (const double q = sign * g.reward(node[i], a) + expect(i, a, bias); q > best + margin)
          best = q, policy[i] = a, changed = true;
      }
    }
    if (!changed) break;
  }
  for (std::uint32_t s = 0; s < g.S; ++s) out.values.push_back(sign * gain[static_cast<std::size_t>(index[g.node0(s)])]);
  return out;
}

}  // namespace ref
