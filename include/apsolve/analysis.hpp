// Graph analysis of the chain an L-periodic policy induces (Boost.Graph).
// Nodes are (phase t, state s, fixed part x of the previous action at phase t) — the
// information App. D's execution rule uses — and edges follow P under a = pi_t(x, s).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "apsolve/model.hpp"
#include "apsolve/policy.hpp"

namespace apsolve {

struct Reachability {
  std::vector<bool> state_reached;  // per state: reached at some phase from the initial states
  std::vector<std::vector<bool>> node_reached;  // per phase t, per s * X_t + x
  std::uint64_t nodes = 0, nodes_reached = 0, edges = 0;
  std::uint32_t states_reached() const;
};

// Breadth-first search from every state with positive initial probability at phase 0.
// Refuses (ResourceError) a graph over `memory_limit` (0: the default) before building it.
Reachability reachable_states(const Model& model, const PeriodicPolicy& policy,
                              std::uint64_t memory_limit = 0);

// The reached part of the chain as Graphviz DOT: one node per reached (phase, state), edges
// labelled with the executed action and probability (App. D's execution, phase by phase).
std::string policy_graph_dot(const Model& model, const PeriodicPolicy& policy,
                             const Reachability& reach);

// Runs Graphviz `dot -Tpng` on a DOT file without a shell (arguments as a vector). Returns
// false when `dot` is not installed or fails.
bool render_png(const std::string& dot_file, const std::string& png_file);

}  // namespace apsolve
