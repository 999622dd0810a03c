// The explicit product MDP over (phase, state, held fixed part) and its graph algorithms:
// the backward searches behind the probability-0/1 sets (Baier & Katoen, Alg. 45-47 in their
// product form) and the maximal end components (iterated strongly connected components).
#include <algorithm>
#include <deque>
#include <stdexcept>
#include <string>

#include <boost/graph/compressed_sparse_row_graph.hpp>
#include <boost/graph/strong_components.hpp>

#include "apsolve/table_layout.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/big_memory.hpp"
#include "apsolve/limits.hpp"
#include "detail.hpp"

namespace apsolve::property_detail {

std::uint32_t Product::phase_of(std::uint64_t node) const {
  return static_cast<std::uint32_t>(std::upper_bound(offset.begin(), offset.end(), node) - offset.begin() - 1);
}

std::uint64_t product_bytes(const Model& model, std::uint32_t columns) {
  const Schedule& sc = model.schedule;
  const std::uint64_t nodes = TableLayout(sc, std::max(columns, model.num_states())).entries();  // saturating
  std::uint64_t rows = mul_sat(mul_sat(sc.period(), model.num_states()), sc.num_actions());
  std::uint64_t entries = mul_sat(sc.period(), model.transitions.nnz());
  if (model.has_mask() && nodes < (1ull << 32)) {  // a released hold has up to |A| rows: count them
    rows = entries = 0;
    std::vector<std::uint32_t> actions;
    for (std::uint32_t t = 0; t < sc.period(); ++t)
      for (std::uint32_t s = 0; s < model.num_states(); ++s)
        for (std::uint32_t x = 0; x < sc.fixed_count(t); ++x) {
          candidates(model, t, s, x, actions);
          rows += actions.size();
          for (const std::uint32_t a : actions) entries += model.transitions.row_length(model.row(s, a));
        }
  }
  // CSR and node arrays, predecessor lists, and the working vectors of a solve (about four
  // doubles per node and two per row, plus a quotient copy of the rows).
  return add_sat(add_sat(mul_sat(nodes, 8 + 4 + 8 + 48), mul_sat(rows, 8 + 4 + 4 + 8 + 40)),
                 mul_sat(entries, 4 + 8 + 8 + 12));
}

Product build_product(const Model& model, const Limits& limits, std::uint32_t columns) {
  check_memory("the property's product MDP (phase, state, held values)", product_bytes(model, columns),
               limits.memory_bytes());
  const Schedule& sc = model.schedule;
  const TransitionMatrix& P = model.transitions;
  const std::uint32_t L = sc.period(), S = model.num_states();
  columns = std::max(columns, S);
  const TableLayout layout(sc, columns);  // the product's nodes are the phase tables' entries
  const std::uint64_t N = layout.entries();
  if (N >= kNone) throw ResourceError("the property's product has more than 2^32 - 1 nodes");
  PropertyMdp mdp;
  mdp.phase.resize(N), mdp.state.resize(N), mdp.fixed.resize(N), mdp.start.resize(S);
  for (std::uint32_t s = 0; s < S; ++s) mdp.start[s] = layout.offset(0) + s;
  // The arrays are written through pointers into storage sized for the entries (a builder's
  // call and growth check per entry cost as much as the whole solve at 10^7 entries; under a
  // mask, where a node may have more rows, it grows per row), then trimmed to the positive ones.
  const std::uint64_t rows = std::uint64_t{L} * S * sc.num_actions(), most = std::uint64_t{L} * P.nnz();
  const unsigned threads = limits.threads;
  TransitionMatrix::Arrays a;
  resize_big(a.column, most, threads), resize_big(a.value, most, threads);
  a.row_start.clear(), a.row_start.reserve(rows + 1);
  prepare_big_block(a.row_start.data(), (rows + 1) * sizeof(std::uint64_t), threads);
  a.row_start.push_back(0);
  mdp.reward.reserve(rows);
  prepare_big_block(mdp.reward.data(), rows * sizeof(double), threads);
  a.group_start.reserve(N + 1);
  std::uint32_t* column = a.column.data();
  double* value = a.value.data();
  std::uint64_t k = 0;
  std::vector<std::uint32_t> actions;
  for (std::uint32_t t = 0; t < L; ++t) {
    const std::uint32_t u = (t + 1) % L, X = sc.fixed_count(t), Xn = sc.fixed_count(u);
    for (std::uint32_t s = 0; s < columns; ++s)
      for (std::uint32_t x = 0; x < X; ++x) {
        const std::uint64_t node = layout.offset(t) + std::uint64_t{s} * X + x;
        mdp.phase[node] = t, mdp.state[node] = s, mdp.fixed[node] = x;
        if (s >= S) {  // a ghost: another rank's node, no rows here
          a.group_start.push_back(a.row_start.size() - 1);
          continue;
        }
        candidates(model, t, s, x, actions);  // the persistence rule under a mask
        for (const std::uint32_t act : actions) {
          const std::uint64_t r = model.row(s, act), xn = sc.fixed_part(u, act);
          const std::uint64_t base = layout.offset(u) + xn;
          if (k + P.row_length(r) > a.column.size()) {  // a mask's released holds: more rows
            a.column.resize(2 * (k + P.row_length(r))), a.value.resize(a.column.size());
            column = a.column.data(), value = a.value.data();
          }
          for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j)
            if (P.value()[j] > 0)
              column[k] = static_cast<std::uint32_t>(base + std::uint64_t{P.column()[j]} * Xn), value[k++] = P.value()[j];
          a.row_start.push_back(k);
          mdp.reward.push_back(model.reward[r]);
        }
        a.group_start.push_back(a.row_start.size() - 1);
      }
  }
  a.column.resize(k), a.value.resize(k);
  // Dropping zeros keeps each row stochastic; the successors stay distinct and in range.
  mdp.transitions = TransitionMatrix::from_checked_arrays(std::move(a));
  return finish_product(model, std::move(mdp), threads, columns);
}

Product finish_product(const Model& model, PropertyMdp mdp, unsigned threads, std::uint32_t columns) {
  const Schedule& sc = model.schedule;
  Product p;
  p.period = sc.period();
  p.states = model.num_states();
  p.columns = std::max(columns, p.states);
  p.M = std::move(mdp.transitions);
  p.reward = std::move(mdp.reward);
  p.state = std::move(mdp.phase);  // checked below, then replaced by the states
  const std::uint64_t N = p.M.num_states();
  const auto& gs = p.M.group_start();
  auto bad = [](const std::string& what) { throw std::invalid_argument("property MDP: " + what); };
  if (N >= kNone) throw ResourceError("the property's MDP has more than 2^32 - 1 nodes");
  std::vector<std::uint32_t> actions;
  p.action.reserve(p.M.num_rows());
  prepare_big_block(p.action.data(), p.M.num_rows() * sizeof(std::uint32_t), threads);
  if (p.state.size() != N || mdp.state.size() != N || mdp.fixed.size() != N || p.reward.size() != p.M.num_rows() ||
      mdp.start.size() != p.states)
    bad("the per-node, per-row and per-state arrays do not match the matrix");
  p.offset.assign(p.period + 1, 0);
  for (std::uint64_t v = 0; v < N; ++v) {
    const std::uint32_t t = p.state[v];
    if (t >= p.period || (v > 0 && t < p.state[v - 1])) bad("nodes are not in phase order");
    if (mdp.state[v] >= p.columns || mdp.fixed[v] >= sc.fixed_count(t)) bad("a node's state or fixed part does not fit its phase");
    if (mdp.state[v] >= p.states) actions.clear();  // a ghost has no rows
    else candidates(model, t, mdp.state[v], mdp.fixed[v], actions);
    if (gs[v + 1] - gs[v] != actions.size()) bad("a node's rows are not its candidates");
    p.action.insert(p.action.end(), actions.begin(), actions.end());
    ++p.offset[t + 1];
  }
  for (std::uint32_t t = 0; t < p.period; ++t) p.offset[t + 1] += p.offset[t];
  for (std::uint32_t s = 0; s < p.states; ++s)
    if (mdp.start[s] >= p.offset[1] || mdp.state[mdp.start[s]] != s) bad("a start node is not its state's at phase 0");
  p.state = std::move(mdp.state);
  p.fixed = std::move(mdp.fixed);
  p.start = std::move(mdp.start);
  resize_big(p.row_node, p.rows(), threads);
  for (std::uint64_t v = 0; v < N; ++v)
    for (std::uint64_t r = gs[v]; r < gs[v + 1]; ++r) p.row_node[r] = static_cast<std::uint32_t>(v);
  add_predecessors(p, threads);
  return p;
}

void add_predecessors(Product& p, unsigned threads) {
  const std::uint64_t N = p.nodes();
  const auto& rs = p.M.row_start();
  const auto& col = p.M.column();
  p.pred_start.assign(N + 1, 0);
  for (std::uint32_t c : col) ++p.pred_start[c + 1];
  for (std::uint64_t v = 0; v < N; ++v) p.pred_start[v + 1] += p.pred_start[v];
  resize_big(p.pred_row, col.size(), threads);
  std::vector<std::uint64_t> fill(p.pred_start.begin(), p.pred_start.end() - 1);
  for (std::uint64_t r = 0; r < p.rows(); ++r)
    for (std::uint64_t j = rs[r]; j < rs[r + 1]; ++j) p.pred_row[fill[col[j]]++] = r;
}

Mask lift(const Product& p, const std::vector<char>& state_mask) {
  Mask m(p.nodes());
  for (std::uint64_t v = 0; v < p.nodes(); ++v) m[v] = !p.ghost(v) && state_mask[p.state[v]];
  return m;
}

Mask exists_reach(const Product& p, const Mask& target, const Mask& allowed, const Mask& row_ok,
                  std::vector<std::uint64_t>* via) {
  Mask in = target;
  std::deque<std::uint64_t> queue;
  for (std::uint64_t v = 0; v < p.nodes(); ++v)
    if (in[v]) queue.push_back(v);
  while (!queue.empty()) {
    const std::uint64_t v = queue.front();
    queue.pop_front();
    for (std::uint64_t k = p.pred_start[v]; k < p.pred_start[v + 1]; ++k) {
      const std::uint64_t r = p.pred_row[k], u = p.row_node[r];
      if (in[u] || !allowed[u] || (!row_ok.empty() && !row_ok[r])) continue;
      in[u] = 1;
      if (via) (*via)[u] = r;
      queue.push_back(u);
    }
  }
  return in;
}

Mask forall_reach(const Product& p, const Mask& target, const Mask& allowed) {
  Mask in = target, row_hit(p.rows(), 0);
  std::vector<std::uint32_t> hits(p.nodes(), 0);
  std::deque<std::uint64_t> queue;
  for (std::uint64_t v = 0; v < p.nodes(); ++v)
    if (in[v]) queue.push_back(v);
  const auto& gs = p.M.group_start();
  while (!queue.empty()) {
    const std::uint64_t v = queue.front();
    queue.pop_front();
    for (std::uint64_t k = p.pred_start[v]; k < p.pred_start[v + 1]; ++k) {
      const std::uint64_t r = p.pred_row[k], u = p.row_node[r];
      if (row_hit[r]) continue;
      row_hit[r] = 1;
      if (++hits[u] == gs[u + 1] - gs[u] && !in[u] && allowed[u]) in[u] = 1, queue.push_back(u);
    }
  }
  return in;
}

Mask prob1_exists(const Product& p, const Mask& target, const Mask& allowed,
                  std::vector<std::uint64_t>& via, const Mask& rows) {
  const auto& rs = p.M.row_start();
  const auto& col = p.M.column();
  Mask U = exists_reach(p, target, allowed, rows);
  Mask row_ok(p.rows());
  for (;;) {
    for (std::uint64_t r = 0; r < p.rows(); ++r) {
      bool ok = rows.empty() || rows[r];
      for (std::uint64_t j = rs[r]; j < rs[r + 1] && ok; ++j) ok = U[col[j]];
      row_ok[r] = ok;
    }
    Mask allowed_u(p.nodes());
    for (std::uint64_t v = 0; v < p.nodes(); ++v) allowed_u[v] = allowed[v] && U[v];
    Mask R = exists_reach(p, target, allowed_u, row_ok, &via);
    if (R == U) return U;
    U = std::move(R);
  }
}

std::vector<std::uint32_t> end_components(const Product& p, const Mask& inside, const Mask& row_ok,
                                          std::uint32_t& count) {
  const std::uint64_t N = p.nodes();
  const auto& gs = p.M.group_start();
  const auto& rs = p.M.row_start();
  const auto& col = p.M.column();
  Mask node_in = inside, row_in(p.rows(), 0);
  for (std::uint64_t r = 0; r < p.rows(); ++r) {
    bool ok = node_in[p.row_node[r]] && (row_ok.empty() || row_ok[r]);
    for (std::uint64_t j = rs[r]; j < rs[r + 1] && ok; ++j) ok = node_in[col[j]];
    row_in[r] = ok;
  }
  std::vector<std::uint32_t> scc(N, kNone);
  using Graph = boost::compressed_sparse_row_graph<boost::directedS>;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  for (bool changed = true; changed;) {
    changed = false;
    for (std::uint64_t v = 0; v < N; ++v) {  // a node without rows is in no end component
      if (!node_in[v]) continue;
      bool any = false;
      for (std::uint64_t r = gs[v]; r < gs[v + 1] && !any; ++r) any = row_in[r];
      if (!any) node_in[v] = 0, changed = true;
    }
    edges.clear();  // rows are in node order: the edges come sorted by source
    for (std::uint64_t r = 0; r < p.rows(); ++r) {
      if (!row_in[r] || !node_in[p.row_node[r]]) continue;
      for (std::uint64_t j = rs[r]; j < rs[r + 1]; ++j) edges.emplace_back(p.row_node[r], col[j]);
    }
    const Graph g(boost::edges_are_sorted, edges.begin(), edges.end(), N);
    std::vector<std::uint32_t> comp(N);
    boost::strong_components(g, boost::make_iterator_property_map(comp.begin(), boost::get(boost::vertex_index, g)));
    for (std::uint64_t v = 0; v < N; ++v) scc[v] = node_in[v] ? comp[v] : kNone;
    for (std::uint64_t r = 0; r < p.rows(); ++r) {  // rows that leave their component go
      if (!row_in[r]) continue;
      const std::uint32_t c = scc[p.row_node[r]];
      bool stays = c != kNone;
      for (std::uint64_t j = rs[r]; j < rs[r + 1] && stays; ++j) stays = scc[col[j]] == c;
      if (!stays) row_in[r] = 0, changed = true;
    }
  }
  // Renumber the surviving components 0 .. count - 1.
  std::vector<std::uint32_t> id(N, kNone), out(N, kNone);
  count = 0;
  for (std::uint64_t v = 0; v < N; ++v) {
    if (!node_in[v]) continue;
    if (id[scc[v]] == kNone) id[scc[v]] = count++;
    out[v] = id[scc[v]];
  }
  return out;
}

}  // namespace apsolve::property_detail
