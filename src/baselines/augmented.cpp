// The augmented-state baselines: a standard MDP whose state carries what Eq. 4 needs.
//   augmented          node (t, s, prev): prev = the previous joint action. Nodes reachable
//                      from (0, s, 0), s initial, are found by a Boost.Graph BFS over the full
//                      L|S||A| node space; only they are built (Theorem 3: same optimum).
//   augmented-history  node (t, s, h): h = the last L joint actions (oldest first, zeros at
//                      the start); reachable part by a hashed BFS (the full space is
//                      L|S||A|^L). Exponential in L by design: the extra history is redundant.
// A node's actions are the rule's candidates at (t, s, fixed_t(prev)) (candidates,
// model.hpp): compose(t, fixed_t(prev), f) for every free part f, F_t rows, or under a mask the
// available ones, and every available action of s where the hold is released. The optimal
// action depends on prev only through its fixed part at t, so the solution maps to pi_t(x, s)
// directly: pi_t[s * X_t + fixed_t(prev)] = the node's choice.
// Entries of pi that no reached node decides keep initial_policy()'s default; the objective
// is the exact evaluation of the written policy, so it only counts reached nodes' choices.
// A property (solve_augmented_property) is answered on the same reached nodes, from every
// state, by the property solvers: the product route that --compare checks the AP route against.
// Under a mask the reached nodes and a property's rows follow the persistence rule: a node's
// actions are the candidates of (t, s, fixed_t(prev)) (`candidates`, model.hpp).
#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/breadth_first_search.hpp>
#include <chrono>
#include <deque>
#include <unordered_map>

#include "baselines/common.hpp"

namespace apsolve {

using namespace baseline_detail;

namespace {

struct Node {
  std::uint32_t t, s, prev;
};

std::uint64_t free_sum(const Schedule& sc) {  // sum_t F_t
  std::uint64_t f = 0;
  for (std::uint32_t t = 0; t < sc.period(); ++t) f += sc.free_count(t);
  return f;
}

// The rows and entries of the full (t, s, prev) space and its widest node: sum_t F_t rows per
// (s, prev) without a mask; under one, counted from the candidates (a released hold offers
// every available action of s, more than F_t), O(L |S| |A|).
struct NodeRows {
  std::uint64_t rows = 0, entries = 0, widest = 0;
};
NodeRows node_rows(const Model& model) {
  const Schedule& sc = model.schedule;
  NodeRows z;
  if (!model.has_mask()) {
    z.rows = mul_sat(mul_sat(model.num_states(), sc.num_actions()), free_sum(sc));
    z.entries = mul_sat(model.transitions.nnz(), free_sum(sc));
    for (std::uint32_t t = 0; t < sc.period(); ++t) z.widest = std::max<std::uint64_t>(z.widest, sc.free_count(t));
    return z;
  }
  const TransitionMatrix& P = model.transitions;
  for (std::uint32_t s = 0; s < model.num_states(); ++s) {
    std::uint64_t all_rows = 0, all_entries = 0;  // the state's available actions: a released hold's
    for (std::uint32_t a = 0; a < sc.num_actions(); ++a)
      if (model.is_available(model.row(s, a))) ++all_rows, all_entries += P.row_length(model.row(s, a));
    for (std::uint32_t t = 0; t < sc.period(); ++t)
      for (std::uint32_t x = 0, F = sc.free_count(t); x < sc.fixed_count(t); ++x) {
        std::uint64_t rows = 0, entries = 0;
        for (std::uint32_t f = 0; f < F; ++f)
          if (const std::uint64_t r = model.row(s, sc.compose(t, x, f)); model.is_available(r)) ++rows, entries += P.row_length(r);
        if (rows == 0) rows = all_rows, entries = all_entries;
        z.rows = add_sat(z.rows, mul_sat(F, rows));  // F_t previous actions share the fixed part x
        z.entries = add_sat(z.entries, mul_sat(F, entries));
        z.widest = std::max(z.widest, rows);
      }
  }
  return z;
}

// Builds the reached nodes' MDP (successor(i, a, s') gives the node index; the first
// `initial_count` nodes are the initial ones), solves it and fills res with the mapped policy
// and its exact evaluation.
template <class Successor>
void build_and_solve(const Model& model, const BaselineOptions& o, const std::vector<Node>& nodes,
                     std::uint64_t initial_count, Successor&& successor, BaselineResult& res) {
  const Schedule& sc = model.schedule;
  const TransitionMatrix& P = model.transitions;
  TransitionBuilder b;
  std::vector<double> reward;
  std::vector<std::uint32_t> cand;
  for (std::uint64_t i = 0; i < nodes.size(); ++i) {
    const Node& n = nodes[i];
    candidates(model, n.t, n.s, sc.fixed_part(n.t, n.prev), cand);
    for (const std::uint32_t a : cand) {
      const std::uint64_t r = model.row(n.s, a);
      for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j)
        if (P.value()[j] > 0) b.add_entry(successor(i, a, P.column()[j]), P.value()[j]);
      b.end_row();
      reward.push_back(model.reward[r]);
    }
    b.end_state();
  }
  const TransitionMatrix M = b.finish();
  res.solved.states = nodes.size();
  res.solved.actions = M.num_rows();
  res.solved.entries = M.nnz();
  res.solved.bytes = M.bytes() + reward.size() * 8;

  const StandardPiResult pi = solve_standard_pi(M, reward, model.discount, {o.limits});

  res.policy = TableLayout(sc, model.num_states()).initial_policy();
  std::vector<std::vector<char>> set(sc.period());
  for (std::uint32_t t = 0; t < sc.period(); ++t) set[t].assign(res.policy.actions[t].size(), 0);
  double own = 0.0;
  for (std::uint64_t i = 0; i < nodes.size(); ++i) {
    const Node& n = nodes[i];
    const std::uint32_t x = sc.fixed_part(n.t, n.prev);
    const std::uint64_t e = std::uint64_t{n.s} * sc.fixed_count(n.t) + x;
    if (!set[n.t][e]) {
      candidates(model, n.t, n.s, x, cand);
      set[n.t][e] = 1, res.policy.actions[n.t][e] = cand[pi.choice[i]];
    }
    if (i < initial_count) own += model.initial[n.s] * pi.values[i];
  }
  TableLayout(sc, model.num_states()).make_available(model, res.policy);  // the entries no node decides
  res.extra["augmented_states"] = nodes.size();
  res.extra["augmented_objective"] = own;  // the augmented MDP's own optimum
  evaluate_into(model, o, pi.outcome, res);
}

std::uint64_t initial_count(const Model& model) {
  std::uint64_t k = 0;
  for (double p : model.initial) k += p > 0;
  return k;
}

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

BaselineSize augmented_size(const Model& model) {
  const Schedule& sc = model.schedule;
  BaselineSize z;
  z.states = mul_sat(mul_sat(sc.period(), model.num_states()), sc.num_actions());
  const NodeRows rows = node_rows(model);
  z.actions = rows.rows;
  z.entries = rows.entries;
  // The BFS graph (a 24-byte edge list per vertex, 8-byte edges with vector slack), its colour
  // map, the index and node lists (4 + 4 + 12 per vertex), plus the MDP itself.
  z.bytes = add_sat(add_sat(mul_sat(z.states, 24 + 20), mul_sat(z.entries, 24)),
                    mdp_bytes(z.states, z.actions, z.entries));
  return z;
}

namespace {

// The nodes (t, s, prev) reached from (0, s, 0) for the states with seed[s], by a Boost.Graph
// BFS over the full L|S||A| node space, in discovery order (the seeds' nodes first);
// index[id(t, s, prev)] is a node's number, UINT32_MAX where not reached.
struct Reached {
  std::vector<Node> nodes;
  std::vector<std::uint32_t> index;
};

std::uint64_t node_id(const Model& model, std::uint32_t t, std::uint32_t s, std::uint32_t prev) {
  return (std::uint64_t{t} * model.num_states() + s) * model.schedule.num_actions() + prev;
}

Reached reach_augmented(const Model& model, const std::vector<char>& seed) {
  const Schedule& sc = model.schedule;
  const std::uint32_t L = sc.period(), S = model.num_states(), A = sc.num_actions();
  const TransitionMatrix& P = model.transitions;
  const std::uint64_t N = std::uint64_t{L} * S * A;
  using Graph = boost::adjacency_list<boost::vecS, boost::vecS, boost::directedS>;
  Graph g(N + 1);  // vertex N: a source joined to the seeded nodes
  std::vector<std::uint32_t> actions;
  for (std::uint32_t t = 0; t < L; ++t)
    for (std::uint32_t s = 0; s < S; ++s)
      for (std::uint32_t prev = 0; prev < A; ++prev) {
        candidates(model, t, s, sc.fixed_part(t, prev), actions);  // the persistence rule under a mask
        for (const std::uint32_t a : actions) {
          const std::uint64_t r = model.row(s, a);
          for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j)
            if (P.value()[j] > 0)
              boost::add_edge(node_id(model, t, s, prev), node_id(model, (t + 1) % L, P.column()[j], a), g);
        }
      }
  for (std::uint32_t s = 0; s < S; ++s)
    if (seed[s]) boost::add_edge(N, node_id(model, 0, s, 0), g);
  std::vector<boost::default_color_type> color(N + 1);
  Reached out;
  out.index.assign(N, UINT32_MAX);
  struct Visitor : boost::default_bfs_visitor {
    Reached* out;
    std::uint64_t N;
    std::uint32_t S, A;
    void discover_vertex(std::uint64_t v, const Graph&) const {
      if (v == N) return;
      out->index[v] = static_cast<std::uint32_t>(out->nodes.size());
      out->nodes.push_back({static_cast<std::uint32_t>(v / A / S), static_cast<std::uint32_t>(v / A % S),
                            static_cast<std::uint32_t>(v % A)});
    }
  } vis;
  vis.out = &out, vis.N = N, vis.S = S, vis.A = A;
  boost::breadth_first_search(g, boost::vertex(N, g), boost::visitor(vis).color_map(
      boost::make_iterator_property_map(color.begin(), boost::get(boost::vertex_index, g))));
  return out;
}

}  // namespace

BaselineResult solve_augmented(const Model& model, const BaselineOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  check_budget("augmented", augmented_size(model), options);
  const std::uint32_t L = model.schedule.period();
  std::vector<char> seed(model.num_states());
  for (std::uint32_t s = 0; s < model.num_states(); ++s) seed[s] = model.initial[s] > 0;
  const Reached reached = reach_augmented(model, seed);
  const std::vector<Node>& nodes = reached.nodes;
  BaselineResult res;
  res.method = "augmented";
  build_and_solve(model, options, nodes, initial_count(model),
                  [&](std::uint64_t i, std::uint32_t a, std::uint32_t s2) {
                    return reached.index[node_id(model, (nodes[i].t + 1) % L, s2, a)];
                  }, res);
  res.outcome.seconds = since(t0);
  return res;
}

BaselineSize augmented_property_size(const Model& model) {
  BaselineSize z = augmented_size(model);
  // The property solver's additions: node arrays, predecessor lists and its working vectors
  // (as the product's estimate, properties/product.cpp).
  z.bytes = add_sat(z.bytes, add_sat(mul_sat(z.states, 8 + 4 + 4 + 48), add_sat(mul_sat(z.actions, 4 + 40),
                                                                              mul_sat(z.entries, 8 + 12))));
  return z;
}

AugmentedPropertyResult solve_augmented_property(const Model& model, const Property& property,
                                                 const BaselineOptions& options) {
  check_budget("augmented", augmented_property_size(model), options);
  const Schedule& sc = model.schedule;
  const TransitionMatrix& P = model.transitions;
  const std::uint32_t L = sc.period(), S = model.num_states();
  // From every state (a property has values per state), renumbered in id order: phase order.
  const Reached reached = reach_augmented(model, std::vector<char>(S, 1));
  std::vector<std::uint32_t> number(reached.index.size(), UINT32_MAX);
  std::vector<Node> nodes;
  for (std::uint64_t id = 0; id < reached.index.size(); ++id)
    if (reached.index[id] != UINT32_MAX) {
      number[id] = static_cast<std::uint32_t>(nodes.size());
      nodes.push_back(reached.nodes[reached.index[id]]);
    }
  PropertyMdp mdp;
  TransitionBuilder b;
  std::vector<std::uint32_t> actions;
  for (const Node& n : nodes) {
    const std::uint32_t x = sc.fixed_part(n.t, n.prev);
    mdp.phase.push_back(n.t), mdp.state.push_back(n.s), mdp.fixed.push_back(x);
    candidates(model, n.t, n.s, x, actions);  // the rows check_property_on expects
    for (const std::uint32_t a : actions) {
      const std::uint64_t r = model.row(n.s, a);
      for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j)
        if (P.value()[j] > 0) b.add_entry(number[node_id(model, (n.t + 1) % L, P.column()[j], a)], P.value()[j]);
      b.end_row();
      mdp.reward.push_back(model.reward[r]);
    }
    b.end_state();
  }
  mdp.transitions = b.finish();
  for (std::uint32_t s = 0; s < S; ++s) mdp.start.push_back(number[node_id(model, 0, s, 0)]);
  AugmentedPropertyResult res;
  res.solved.states = nodes.size();
  res.solved.actions = mdp.transitions.num_rows();
  res.solved.entries = mdp.transitions.nnz();
  res.solved.bytes = mdp.transitions.bytes() + mdp.reward.size() * 8;
  PropertyOptions po;
  po.limits = options.limits;
  res.result = check_property_on(model, property, std::move(mdp), po);
  return res;
}

BaselineSize augmented_history_size(const Model& model) {
  const Schedule& sc = model.schedule;
  const std::uint32_t L = sc.period();
  std::uint64_t hist = 1;
  for (std::uint32_t k = 0; k < L; ++k) hist = mul_sat(hist, sc.num_actions());
  BaselineSize z;
  z.states = mul_sat(mul_sat(L, model.num_states()), hist);
  z.actions = mul_sat(z.states, node_rows(model).widest);
  z.entries = mul_sat(z.actions, model.transitions.max_row_length());
  // Each key (L + 2 words on the heap behind a 24-byte vector, ~16 bytes of malloc overhead)
  // is held twice, in the hash map (node, hash, bucket: ~40 more) and in the key list, plus a
  // 12-byte node, plus the MDP.
  const std::uint64_t key = 24 + 4ull * (L + 2) + 16;
  z.bytes = add_sat(mul_sat(z.states, 2 * key + 40 + 12), mdp_bytes(z.states, z.actions, z.entries));
  return z;
}

BaselineResult solve_augmented_history(const Model& model, const BaselineOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  check_budget("augmented-history", augmented_history_size(model), options);
  const Schedule& sc = model.schedule;
  const std::uint32_t L = sc.period();
  const TransitionMatrix& P = model.transitions;
  using Key = std::vector<std::uint32_t>;  // t, s, then L actions, oldest first
  struct Hash {
    std::size_t operator()(const Key& k) const {
      std::size_t h = 1469598103934665603ull;
      for (auto v : k) h = (h ^ v) * 1099511628211ull;
      return h;
    }
  };
  std::unordered_map<Key, std::uint32_t, Hash> index;
  std::vector<Key> keys;
  std::vector<Node> nodes;
  auto next_key = [&](const Key& k, std::uint32_t a, std::uint32_t s2) {
    Key n(k.size());
    n[0] = (k[0] + 1) % L, n[1] = s2;
    std::copy(k.begin() + 3, k.end(), n.begin() + 2);
    n.back() = a;
    return n;
  };
  auto visit = [&](Key k) {
    auto [it, fresh] = index.try_emplace(k, static_cast<std::uint32_t>(keys.size()));
    if (fresh) nodes.push_back({k[0], k[1], k.back()}), keys.push_back(std::move(k));
    return it->second;
  };
  for (std::uint32_t s = 0; s < model.num_states(); ++s)
    if (model.initial[s] > 0) {
      Key k(L + 2, 0);
      k[1] = s;
      visit(std::move(k));
    }
  std::vector<std::uint32_t> cand;
  for (std::uint64_t i = 0; i < keys.size(); ++i) {  // BFS: keys grows as nodes are found
    const Node n = nodes[i];
    candidates(model, n.t, n.s, sc.fixed_part(n.t, n.prev), cand);
    for (const std::uint32_t a : cand) {
      const std::uint64_t r = model.row(n.s, a);
      for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j)
        if (P.value()[j] > 0) visit(next_key(keys[i], a, P.column()[j]));
    }
  }
  BaselineResult res;
  res.method = "augmented-history";
  build_and_solve(model, options, nodes, initial_count(model),
                  [&](std::uint64_t i, std::uint32_t a, std::uint32_t s2) {
                    const auto it = index.find(next_key(keys[i], a, s2));
                    return it->second;  // every positive entry was visited
                  }, res);
  res.outcome.seconds = since(t0);
  return res;
}

}  // namespace apsolve
