// Graph analysis of the chain an L-periodic policy induces (Boost.Graph).
// Nodes are (phase t, state s, fixed part x of the previous action at phase t) — the
// information App. D's execution rule uses — and edges follow P under a = pi_t(x, s).
#pragma once
#include <cstdint>
#include <vector>

#include "apsolve/model.hpp"
#include "apsolve/policy.hpp"

namespace apsolve {

struct Reachability {
  std::vector<bool> state_reached;  // per state: reached at some phase from the initial states
  std::uint64_t nodes = 0, nodes_reached = 0, edges = 0;
  std::uint32_t states_reached() const;
};

// Breadth-first search from every state with positive initial probability at phase 0.
// Refuses (ResourceError) a graph over `memory_limit` (0: the default) before building it.
Reachability reachable_states(const Model& model, const PeriodicPolicy& policy,
                              std::uint64_t memory_limit = 0);

}  // namespace apsolve
