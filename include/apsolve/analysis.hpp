// Graph analysis of the chain an L-periodic policy induces (Boost.Graph).
// Nodes are (phase t, state s, fixed part x of the previous action at phase t) — the
// information App. D's execution rule uses — and edges follow P under a = pi_t(x, s).
#pragma once
#include <atomic>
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

// The chain the policy induces on the nodes (phase t, state s, fixed part x) reached from the
// initial distribution (--export-chain): one joint action, node names "(t,s,x)" in (t, s, x)
// order, R(node) = R(s, a) of the action taken there, the model's labels carried to the nodes,
// the initial distribution on the phase-0 nodes (X_0 = 1), the model's discount. Refuses
// (ResourceError) a chain over `memory_limit` (0: the default).
Model induced_chain(const Model& model, const PeriodicPolicy& policy, std::uint64_t memory_limit = 0);

// The reached part of the chain by (phase, state), what --dot draws and the HTML report lays
// out: nodes ordered by (phase, state), edges by (from, to), each edge with the sorted labels
// "ACTION" (probability 1) or "ACTION p=0.25" of the executed actions that take it.
struct PolicyGraph {
  struct Node {
    std::uint32_t phase = 0, state = 0;
  };
  struct Edge {
    std::size_t from = 0, to = 0;  // indices into nodes
    std::vector<std::string> labels;
  };
  std::vector<Node> nodes;
  std::vector<Edge> edges;
};
// Both refuse (ResourceError) a graph, and its DOT text, over `memory_limit` (0: the default)
// before building it (policy_graph_bytes: the estimate, from the reached rows' entries).
PolicyGraph policy_graph(const Model& model, const PeriodicPolicy& policy, const Reachability& reach,
                         std::uint64_t memory_limit = 0);
std::uint64_t policy_graph_bytes(const Model& model, const PeriodicPolicy& policy, const Reachability& reach);

// The reached part of the chain as Graphviz DOT: one node per reached (phase, state), edges
// labelled with the executed action and probability (App. D's execution, phase by phase).
std::string policy_graph_dot(const Model& model, const PeriodicPolicy& policy,
                             const Reachability& reach, std::uint64_t memory_limit = 0);

struct RenderOptions {
  double timeout_seconds = 60;               // then `dot` is stopped (SIGTERM, then SIGKILL)
  std::uint64_t max_bytes = 64ull << 20;     // a PNG larger than this is abandoned
  const std::atomic<bool>* stop = nullptr;   // set: `dot` is stopped, outcome interrupted
};
struct RenderResult {
  enum class Outcome { rendered, not_installed, failed, timed_out, too_large, interrupted };
  Outcome outcome = Outcome::failed;
  std::string png;      // the image, when rendered
  std::string message;  // why not: `dot`'s own error output, the time limit, ...
};
// Runs Graphviz `dot -Tpng` without a shell, the DOT text on its stdin and the PNG read
// from its stdout; every wait is bounded by the time limit and ends when `stop` is set.
RenderResult render_png(const std::string& dot_text, const RenderOptions& options = {});

}  // namespace apsolve
