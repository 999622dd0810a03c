#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/breadth_first_search.hpp>
#include <algorithm>

#include "apsolve/table_layout.hpp"
#include "apsolve/analysis.hpp"
#include "apsolve/limits.hpp"

namespace apsolve {

std::uint32_t Reachability::states_reached() const {
  return static_cast<std::uint32_t>(std::count(state_reached.begin(), state_reached.end(), true));
}

namespace {
struct Discover : boost::default_bfs_visitor {
  std::vector<char>* seen;
  template <class V, class G>
  void discover_vertex(V v, const G&) const { (*seen)[v] = 1; }
};
}  // namespace

Reachability reachable_states(const Model& model, const PeriodicPolicy& policy,
                              std::uint64_t memory_limit) {
  const Schedule& sc = model.schedule;
  const std::uint32_t L = sc.period(), S = model.num_states();
  const TransitionMatrix& P = model.transitions;
  const TableLayout layout(sc, S);  // node (t, s, x) is layout.offset(t) + s X_t + x
  std::vector<std::uint64_t> offset(L + 1, layout.entries());
  for (std::uint32_t t = 0; t < L; ++t) offset[t] = layout.offset(t);
  std::uint64_t edges = 0;
  for (std::uint32_t t = 0; t < L; ++t)
    for (std::uint64_t i = 0; i < policy.actions[t].size(); ++i) {
      const std::uint64_t r = model.row(static_cast<std::uint32_t>(i / sc.fixed_count(t)), policy.actions[t][i]);
      edges += P.row_start()[r + 1] - P.row_start()[r];
    }
  check_memory("the policy's reachability graph", add_sat(mul_sat(offset[L], 40), mul_sat(edges, 24)),
               memory_limit_or_default(memory_limit));

  using Graph = boost::adjacency_list<boost::vecS, boost::vecS, boost::directedS>;
  Graph g(offset[L] + 1);  // the last vertex is a source joined to the initial states
  const std::uint64_t source = offset[L];
  for (std::uint32_t t = 0; t < L; ++t) {
    const std::uint32_t u = (t + 1) % L, X = sc.fixed_count(t);
    for (std::uint64_t i = 0; i < policy.actions[t].size(); ++i) {
      const std::uint32_t s = static_cast<std::uint32_t>(i / X), a = policy.actions[t][i];
      const std::uint64_t r = model.row(s, a), xn = sc.fixed_part(u, a), Xn = sc.fixed_count(u);
      for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j)
        if (P.value()[j] > 0) boost::add_edge(offset[t] + i, offset[u] + P.column()[j] * Xn + xn, g);
    }
  }
  for (std::uint32_t s = 0; s < S; ++s)
    if (model.initial[s] > 0) boost::add_edge(source, offset[0] + s, g);  // X_0 = 1

  std::vector<char> seen(offset[L] + 1, 0);
  Discover vis;
  vis.seen = &seen;
  boost::breadth_first_search(g, boost::vertex(source, g), boost::visitor(vis));

  Reachability out;
  out.state_reached.assign(S, false);
  out.node_reached.resize(L);
  out.nodes = offset[L];
  out.edges = boost::num_edges(g);
  for (std::uint32_t t = 0; t < L; ++t) {
    const std::uint32_t X = sc.fixed_count(t);
    out.node_reached[t].assign(std::uint64_t{S} * X, false);
    for (std::uint64_t i = 0; i < std::uint64_t{S} * X; ++i)
      if (seen[offset[t] + i]) out.state_reached[i / X] = true, out.node_reached[t][i] = true, ++out.nodes_reached;
  }
  return out;
}

}  // namespace apsolve
