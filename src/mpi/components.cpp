// The end components of a part of a distributed product: every rank sends its nodes of the part
// with their rows that stay in it (graph only: ids, no probabilities), and every rank (Pmax and
// Rmin: the undecided part, after the distributed probability-0/1 sets usually a small share)
// or rank 0 alone (LRA: the whole product's graph) builds one Product of them and runs the
// serial end_components on it.
#include <algorithm>
#include <climits>
#include <deque>
#include <optional>
#include <span>

#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "apsolve/limits.hpp"
#include "components.hpp"

namespace apsolve::mpi {

using namespace property_detail;

std::vector<std::uint64_t> global_nodes(const DistributedOperators& ops, const Product& p) {
  const RowSlice& sl = ops.slice();
  const Schedule& sc = sl.local.schedule;
  std::vector<std::uint64_t> gid(p.nodes());
  std::uint64_t base = 0;  // the first global node of phase t
  for (std::uint32_t t = 0; t < p.period; ++t) {
    const std::uint32_t X = sc.fixed_count(t);
    for (std::uint64_t v = p.offset[t]; v < p.offset[t + 1]; ++v) {
      const std::uint32_t s = p.state[v] < sl.count ? sl.first + p.state[v] : sl.ghosts[p.state[v] - sl.count];
      gid[v] = base + std::uint64_t{s} * X + p.fixed[v];
    }
    base += std::uint64_t{ops.global_states()} * X;
  }
  return gid;
}

std::uint64_t gathered_bytes(std::uint64_t nodes, std::uint64_t rows, std::uint64_t entries) {
  // Per node: the sent id and row count, the graph's group and predecessor starts, the id
  // lookup, end_components' masks and ids, the walk's (96 bytes). Per row: its entry count,
  // start and node, the walk's choice (32). Per entry: the sent id, the graph's column and
  // predecessor, Boost's edge and CSR target (32).
  return add_sat(add_sat(mul_sat(nodes, 96), mul_sat(rows, 32)), mul_sat(entries, 32));
}

namespace {

template <class T>
MPI_Datatype mpi_type();
template <>
MPI_Datatype mpi_type<std::uint64_t>() { return MPI_UINT64_T; }
template <>
MPI_Datatype mpi_type<std::uint32_t>() { return MPI_UINT32_T; }

// Every rank's `mine`, concatenated in rank order, on every rank (Allgatherv) or on rank 0
// alone (Gatherv; empty elsewhere). counts and displs (if given) receive each rank's part.
template <class T>
std::vector<T> gather_parts(MPI_Comm comm, const std::vector<T>& mine, GatherAt at, std::vector<int>* counts_out = nullptr,
                            std::vector<int>* displs_out = nullptr) {
  int size = 1, rank = 0;
  MPI_Comm_size(comm, &size);
  MPI_Comm_rank(comm, &rank);
  int n = static_cast<int>(mine.size());
  std::vector<int> counts(size), displs(size, 0);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int r = 1; r < size; ++r) displs[r] = displs[r - 1] + counts[r - 1];
  const std::size_t total = static_cast<std::size_t>(displs[size - 1]) + counts[size - 1];
  std::vector<T> all(at == GatherAt::every_rank || rank == 0 ? total : 0);
  if (at == GatherAt::every_rank)
    MPI_Allgatherv(mine.data(), n, mpi_type<T>(), all.data(), counts.data(), displs.data(), mpi_type<T>(), comm);
  else
    MPI_Gatherv(mine.data(), n, mpi_type<T>(), all.data(), counts.data(), displs.data(), mpi_type<T>(), 0, comm);
  if (counts_out) *counts_out = counts;
  if (displs_out) *displs_out = displs;
  return all;
}

// Rank 0's per-graph-node values sent back to their owners (each rank its own nodes).
template <class T>
std::vector<T> scatter_nodes(MPI_Comm comm, const GatheredComponents& g, const std::vector<T>& all) {
  std::vector<T> mine(g.local_node.size());
  MPI_Scatterv(all.data(), g.node_counts.data(), g.node_displs.data(), mpi_type<T>(), mine.data(),
               static_cast<int>(mine.size()), mpi_type<T>(), 0, comm);
  return mine;
}

}  // namespace

GatheredComponents gather_end_components(const DistributedOperators& ops, const Product& p, const Mask& inside,
                                         std::uint64_t held, std::uint64_t memory_limit, const Mask& row_ok,
                                         GatherAt at) {
  const auto& gs = p.M.group_start();
  const auto& rs = p.M.row_start();
  const auto& col = p.M.column();
  const std::vector<std::uint64_t> gid = global_nodes(ops, p);
  GatheredComponents g;
  g.at = at;
  // This rank's part: its inside nodes, their rows (with row_ok) whose successors are all
  // inside (no other row can belong to an end component inside), the successors as global ids.
  std::vector<std::uint64_t> node_gid, node_rows, row_entries, entry_gid;
  for (std::uint64_t v = 0; v < p.nodes(); ++v) {
    if (p.ghost(v) || !inside[v]) continue;
    g.local_node.push_back(v), node_gid.push_back(gid[v]);
    std::uint64_t kept = 0;
    for (std::uint64_t r = gs[v]; r < gs[v + 1]; ++r) {
      bool in = row_ok.empty() || row_ok[r];
      for (std::uint64_t j = rs[r]; j < rs[r + 1] && in; ++j) in = inside[col[j]];
      if (!in) continue;
      ++kept, row_entries.push_back(rs[r + 1] - rs[r]), g.owner_row.push_back(r);
      for (std::uint64_t j = rs[r]; j < rs[r + 1]; ++j) entry_gid.push_back(gid[col[j]]);
    }
    node_rows.push_back(kept);
  }
  const std::uint64_t nodes = ops.sum(node_gid.size()), rows = ops.sum(row_entries.size()),
                      entries = ops.sum(entry_gid.size());
  const bool holds = at == GatherAt::every_rank || ops.rank() == 0;
  const char* where = at == GatherAt::every_rank ? "on every rank" : "on rank 0";
  std::optional<Failure> failure;  // agreed on before the gathering (held differs by rank)
  try {
    if (nodes >= kNone || rows > INT_MAX || entries > INT_MAX)  // MPI's counts are int
      throw ResourceError(fmt::format("the {} of the product ({} nodes, {} rows, {} entries) is too large to gather "
                                      "for its end components", at == GatherAt::every_rank ? "undecided part" : "graph",
                                      nodes, rows, entries));
    if (holds)
      check_memory(fmt::format("the {} of the product gathered {} for its end components ({} nodes, {} rows, {} "
                               "entries) beside the rank's own product",
                               at == GatherAt::every_rank ? "undecided part" : "graph", where, nodes, rows, entries),
                   add_sat(held, gathered_bytes(nodes, rows, entries)), memory_limit);
  } catch (const ResourceError& e) {
    failure = Failure{2, e.what()};
  }
  if (auto code = agree_on_failure(ops.comm(), failure)) throw ReportedFailure(*code);
  MPI_Comm comm = ops.comm();
  std::vector<int> row_counts;
  g.graph_gid = gather_parts(comm, node_gid, at, &g.node_counts, &g.node_displs);
  const std::vector<std::uint64_t> all_rows = gather_parts(comm, node_rows, at);
  const std::vector<std::uint64_t> all_entries = gather_parts(comm, row_entries, at, &row_counts, &g.row_displs);
  const std::vector<std::uint64_t> all_succ = gather_parts(comm, entry_gid, at);
  std::vector<std::uint64_t>().swap(entry_gid);
  // The graph: nodes in rank order, successors renumbered through a sorted id lookup.
  const std::uint64_t N = g.graph_gid.size();
  std::vector<std::pair<std::uint64_t, std::uint32_t>> lookup(N);
  for (std::uint64_t i = 0; i < N; ++i) lookup[i] = {g.graph_gid[i], static_cast<std::uint32_t>(i)};
  std::sort(lookup.begin(), lookup.end());
  auto index = [&](std::uint64_t id) {
    return std::lower_bound(lookup.begin(), lookup.end(), std::pair<std::uint64_t, std::uint32_t>{id, 0})->second;
  };
  if (holds) {
    TransitionMatrix::Arrays a;
    a.group_start.resize(N + 1, 0), a.row_start.resize(all_entries.size() + 1, 0);
    for (std::uint64_t i = 0; i < N; ++i) a.group_start[i + 1] = a.group_start[i] + all_rows[i];
    for (std::uint64_t r = 0; r < all_entries.size(); ++r) a.row_start[r + 1] = a.row_start[r] + all_entries[r];
    a.column.resize(all_succ.size());
    for (std::uint64_t j = 0; j < all_succ.size(); ++j) a.column[j] = index(all_succ[j]);
    Product& G = g.graph;
    G.period = p.period;
    G.M = TransitionMatrix::from_checked_arrays(std::move(a));
    G.row_node.resize(G.rows());
    for (std::uint64_t i = 0; i < N; ++i)
      for (std::uint64_t r = G.M.group_start()[i]; r < G.M.group_start()[i + 1]; ++r)
        G.row_node[r] = static_cast<std::uint32_t>(i);
    add_predecessors(G, 1);
    g.graph_class = end_components(G, Mask(N, 1), {}, g.count);
  }
  // Each local node's component: the owned ones by position, the ghosts by id (or, gathered
  // on rank 0, from their owners, as values of the phase tables' exchange: ids below 2^32 are
  // exact doubles).
  g.of_node.assign(p.nodes(), kNone);
  if (at == GatherAt::every_rank) {
    const std::uint64_t first = static_cast<std::uint64_t>(g.node_displs[ops.rank()]);
    for (std::uint64_t i = 0; i < g.local_node.size(); ++i) g.of_node[g.local_node[i]] = g.graph_class[first + i];
    for (std::uint64_t v = 0; v < p.nodes(); ++v)
      if (p.ghost(v) && inside[v]) g.of_node[v] = g.graph_class[index(gid[v])];
    return g;
  }
  MPI_Bcast(&g.count, 1, MPI_UINT32_T, 0, comm);
  const std::vector<std::uint32_t> mine = scatter_nodes(comm, g, g.graph_class);
  std::vector<double> id(p.nodes(), -1.0);
  for (std::uint64_t i = 0; i < g.local_node.size(); ++i)
    if (mine[i] != kNone) id[g.local_node[i]] = mine[i];
  for (std::uint32_t t = 0; t < p.period; ++t)
    ops.exchange(t, std::span<double>(id.data() + p.offset[t], p.offset[t + 1] - p.offset[t]));
  for (std::uint64_t v = 0; v < p.nodes(); ++v)
    if (id[v] >= 0.0) g.of_node[v] = static_cast<std::uint32_t>(id[v]);
  return g;
}

void walk_in_components(const DistributedOperators& ops, const GatheredComponents& g,
                        const std::vector<std::uint64_t>& exit, std::vector<std::uint64_t>& choice) {
  const std::uint64_t N = g.graph.nodes();
  const bool holds = g.at == GatherAt::every_rank || ops.rank() == 0;
  // Per graph node: the chosen row's index among its owner's graph rows (UINT64_MAX: none).
  std::vector<std::uint64_t> local_row(holds ? N : 0, UINT64_MAX);
  if (holds) {
    Mask placed(N, 0);
    std::deque<std::uint64_t> queue;
    for (std::uint64_t i = 0; i < N; ++i) {
      const std::uint32_t m = g.graph_class[i];
      if (m != kNone && exit[m] == g.graph_gid[i]) placed[i] = 1, queue.push_back(i);
    }
    std::vector<std::uint64_t> graph_choice(N, kNoRow);
    walk_to_exits(g.graph, g.graph_class, placed, queue, graph_choice);
    for (std::size_t k = 0; k < g.node_counts.size(); ++k)
      for (int i = g.node_displs[k]; i < g.node_displs[k] + g.node_counts[k]; ++i)
        if (graph_choice[i] != kNoRow) local_row[i] = graph_choice[i] - static_cast<std::uint64_t>(g.row_displs[k]);
  }
  std::vector<std::uint64_t> mine;
  if (g.at == GatherAt::root) {
    mine = scatter_nodes(ops.comm(), g, local_row);
  } else {
    const auto first = static_cast<std::size_t>(g.node_displs[ops.rank()]);
    mine.assign(local_row.begin() + static_cast<std::ptrdiff_t>(first),
                local_row.begin() + static_cast<std::ptrdiff_t>(first + g.local_node.size()));
  }
  for (std::uint64_t i = 0; i < g.local_node.size(); ++i)
    if (mine[i] != UINT64_MAX) choice[g.local_node[i]] = g.owner_row[mine[i]];
}

}  // namespace apsolve::mpi
