// Internal to src/mpi: the maximal end components of the undecided part of the distributed
// product, found by gathering that part on every rank and running the serial decomposition
// (property_detail::end_components) on it (docs/mpi.md, "End components, gathered").
#pragma once
#include <cstdint>
#include <vector>

#include "apsolve/mpi/distributed.hpp"
#include "properties/detail.hpp"

namespace apsolve::mpi {

// Global node ids: the node (t, s, x) of global state s numbered as a serial product's.
std::vector<std::uint64_t> global_nodes(const DistributedOperators& ops, const property_detail::Product& p);

// Where the gathered part lives: on every rank (Pmax, Rmin: an undecided part, usually small)
// or on rank 0 alone (LRA: the whole product's graph), which sends each rank its nodes'
// components and, for the policy, its members' rows.
enum class GatherAt { every_rank, root };

struct GatheredComponents {
  GatherAt at = GatherAt::every_rank;
  std::uint32_t count = 0;             // components, ids 0 .. count - 1, the same on every rank
  std::vector<std::uint32_t> of_node;  // per local node (owned and ghost): its component or kNone
  // The gathered subgraph (every rank's, or rank 0's alone): the `inside` nodes of all ranks
  // (rank order) with their rows that stay inside, without probabilities (the decomposition
  // and the walk need none).
  property_detail::Product graph;
  std::vector<std::uint32_t> graph_class;  // per graph node: its component or kNone
  std::vector<std::uint64_t> graph_gid;
  std::vector<int> node_counts, node_displs, row_displs;  // per rank: its graph nodes, first node, first row
  std::vector<std::uint64_t> local_node;   // this rank's graph nodes, as local nodes
  std::vector<std::uint64_t> owner_row;    // this rank's graph rows, as its product rows
};
// The bytes that gathering `nodes`, `rows` and `entries` (totals over all ranks) takes on each
// rank, with the decomposition's work arrays.
std::uint64_t gathered_bytes(std::uint64_t nodes, std::uint64_t rows, std::uint64_t entries);
// Collective. `inside` valid on the ghost nodes too; `row_ok` (empty: all) the rows an end
// component may use (R[F]'s zero-reward rows). Where the gathered part beside `held` (the
// bytes the rank holds already: its product) exceeds memory_limit on a rank that holds it, or
// the part exceeds MPI's int counts: ReportedFailure on every rank (agree_on_failure, exit
// status 2). With GatherAt::root the ghosts' components come from their owners (exchange).
GatheredComponents gather_end_components(const DistributedOperators& ops, const property_detail::Product& p,
                                         const property_detail::Mask& inside, std::uint64_t held,
                                         std::uint64_t memory_limit, const property_detail::Mask& row_ok = {},
                                         GatherAt at = GatherAt::every_rank);
// The policy inside the components: exit[m] the global node id of component m's exit (whose
// row its owner has put in `choice`; UINT64_MAX: none); every other member a row towards it
// (walk_to_exits on the gathered graph, by the rank that holds it), written into `choice` for
// this rank's members. Collective.
void walk_in_components(const DistributedOperators& ops, const GatheredComponents& g,
                        const std::vector<std::uint64_t>& exit, std::vector<std::uint64_t>& choice);

}  // namespace apsolve::mpi
