// The end components of the undecided part of a distributed product: every rank sends its
// undecided nodes with their rows that stay undecided (MPI_Allgatherv), every rank builds the
// same small Product of them and runs the serial end_components on it. Only that part moves:
// after the distributed probability-0/1 sets it is usually a small share of the product.
#include <algorithm>
#include <climits>
#include <deque>
#include <optional>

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
  // owner row, start and node (32). Per entry: the sent id and probability, the graph's column,
  // value and predecessor, Boost's edge and CSR target (48).
  return add_sat(add_sat(mul_sat(nodes, 96), mul_sat(rows, 32)), mul_sat(entries, 48));
}

namespace {

template <class T>
MPI_Datatype mpi_type();
template <>
MPI_Datatype mpi_type<std::uint64_t>() { return MPI_UINT64_T; }
template <>
MPI_Datatype mpi_type<double>() { return MPI_DOUBLE; }

// Every rank's `mine`, concatenated in rank order; displacement of this rank's part in *first.
template <class T>
std::vector<T> all_gather(MPI_Comm comm, const std::vector<T>& mine, std::uint64_t* first = nullptr) {
  int size = 1, rank = 0;
  MPI_Comm_size(comm, &size);
  MPI_Comm_rank(comm, &rank);
  int n = static_cast<int>(mine.size());
  std::vector<int> counts(size), displs(size, 0);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int r = 1; r < size; ++r) displs[r] = displs[r - 1] + counts[r - 1];
  std::vector<T> all(static_cast<std::size_t>(displs[size - 1]) + counts[size - 1]);
  MPI_Allgatherv(mine.data(), n, mpi_type<T>(), all.data(), counts.data(), displs.data(), mpi_type<T>(), comm);
  if (first) *first = static_cast<std::uint64_t>(displs[rank]);
  return all;
}

}  // namespace

GatheredComponents gather_end_components(const DistributedOperators& ops, const Product& p, const Mask& inside,
                                         std::uint64_t held, std::uint64_t memory_limit, const Mask& row_ok) {
  const auto& gs = p.M.group_start();
  const auto& rs = p.M.row_start();
  const auto& col = p.M.column();
  const auto& val = p.M.value();
  const std::vector<std::uint64_t> gid = global_nodes(ops, p);
  GatheredComponents g;
  // This rank's part: its inside nodes, their rows (with row_ok) whose successors are all
  // inside (no other row can belong to an end component inside), the successors as global ids.
  std::vector<std::uint64_t> node_gid, node_rows, row_entries, entry_gid;
  std::vector<double> entry_p;
  for (std::uint64_t v = 0; v < p.nodes(); ++v) {
    if (p.ghost(v) || !inside[v]) continue;
    g.local_node.push_back(v), node_gid.push_back(gid[v]);
    std::uint64_t kept = 0;
    for (std::uint64_t r = gs[v]; r < gs[v + 1]; ++r) {
      bool in = row_ok.empty() || row_ok[r];
      for (std::uint64_t j = rs[r]; j < rs[r + 1] && in; ++j) in = inside[col[j]];
      if (!in) continue;
      ++kept, row_entries.push_back(rs[r + 1] - rs[r]), g.owner_row.push_back(r);
      for (std::uint64_t j = rs[r]; j < rs[r + 1]; ++j) entry_gid.push_back(gid[col[j]]), entry_p.push_back(val[j]);
    }
    node_rows.push_back(kept);
  }
  const std::uint64_t nodes = ops.sum(node_gid.size()), rows = ops.sum(row_entries.size()),
                      entries = ops.sum(entry_gid.size());
  std::optional<Failure> failure;  // agreed on before the gathering (held differs by rank)
  try {
    if (nodes >= kNone || rows > INT_MAX || entries > INT_MAX)  // MPI's counts are int
      throw ResourceError(fmt::format("the undecided part of the product ({} nodes, {} rows, {} entries) is too "
                                      "large to gather for its end components", nodes, rows, entries));
    check_memory(fmt::format("the undecided part of the product gathered on every rank for its end components ({} "
                             "nodes, {} rows, {} entries) beside the rank's own product", nodes, rows, entries),
                 add_sat(held, gathered_bytes(nodes, rows, entries)), memory_limit);
  } catch (const ResourceError& e) {
    failure = Failure{2, e.what()};
  }
  if (auto code = agree_on_failure(ops.comm(), failure)) throw ReportedFailure(*code);
  MPI_Comm comm = ops.comm();
  g.graph_gid = all_gather(comm, node_gid, &g.first);
  g.owner_row = all_gather(comm, g.owner_row);
  const std::vector<std::uint64_t> all_rows = all_gather(comm, node_rows), all_entries = all_gather(comm, row_entries),
                                   all_succ = all_gather(comm, entry_gid);
  std::vector<double> all_p = all_gather(comm, entry_p);
  // The graph: nodes in rank order, successors renumbered through a sorted id lookup.
  const std::uint64_t N = g.graph_gid.size();
  std::vector<std::pair<std::uint64_t, std::uint32_t>> lookup(N);
  for (std::uint64_t i = 0; i < N; ++i) lookup[i] = {g.graph_gid[i], static_cast<std::uint32_t>(i)};
  std::sort(lookup.begin(), lookup.end());
  auto index = [&](std::uint64_t id) {
    return std::lower_bound(lookup.begin(), lookup.end(), std::pair<std::uint64_t, std::uint32_t>{id, 0})->second;
  };
  TransitionMatrix::Arrays a;
  a.group_start.resize(N + 1, 0), a.row_start.resize(all_entries.size() + 1, 0);
  for (std::uint64_t i = 0; i < N; ++i) a.group_start[i + 1] = a.group_start[i] + all_rows[i];
  for (std::uint64_t r = 0; r < all_entries.size(); ++r) a.row_start[r + 1] = a.row_start[r] + all_entries[r];
  a.column.resize(all_succ.size());
  for (std::uint64_t j = 0; j < all_succ.size(); ++j) a.column[j] = index(all_succ[j]);
  a.value = std::move(all_p);
  Product& G = g.graph;
  G.period = p.period;
  G.M = TransitionMatrix::from_checked_arrays(std::move(a));
  G.row_node.resize(G.rows());
  for (std::uint64_t i = 0; i < N; ++i)
    for (std::uint64_t r = G.M.group_start()[i]; r < G.M.group_start()[i + 1]; ++r)
      G.row_node[r] = static_cast<std::uint32_t>(i);
  add_predecessors(G, 1);
  g.graph_class = end_components(G, Mask(N, 1), {}, g.count);
  // Each local node's component: the owned ones by position, the ghosts by id.
  g.of_node.assign(p.nodes(), kNone);
  for (std::uint64_t i = 0; i < g.local_node.size(); ++i) g.of_node[g.local_node[i]] = g.graph_class[g.first + i];
  for (std::uint64_t v = 0; v < p.nodes(); ++v)
    if (p.ghost(v) && inside[v]) g.of_node[v] = g.graph_class[index(gid[v])];
  return g;
}

void walk_in_components(const GatheredComponents& g, const std::vector<std::uint64_t>& exit,
                        std::vector<std::uint64_t>& choice) {
  const std::uint64_t N = g.graph.nodes();
  Mask placed(N, 0);
  std::deque<std::uint64_t> queue;
  for (std::uint64_t i = 0; i < N; ++i) {
    const std::uint32_t m = g.graph_class[i];
    if (m != kNone && exit[m] == g.graph_gid[i]) placed[i] = 1, queue.push_back(i);
  }
  std::vector<std::uint64_t> graph_choice(N, kNoRow);
  walk_to_exits(g.graph, g.graph_class, placed, queue, graph_choice);
  for (std::uint64_t i = 0; i < g.local_node.size(); ++i) {
    const std::uint64_t r = graph_choice[g.first + i];
    if (r != kNoRow) choice[g.local_node[i]] = g.owner_row[r];
  }
}

}  // namespace apsolve::mpi
