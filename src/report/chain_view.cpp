// The report's chain section: the reached (phase, state) graph of analysis.hpp (the one
// --dot writes), laid out here without Graphviz: one column per phase, the states of a column
// in model order, edges to the next column (and from the last phase back to the first).
#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/format.h>

#include "apsolve/table_layout.hpp"
#include "apsolve/analysis.hpp"
#include "apsolve/errors.hpp"
#include "report/sections.hpp"
#include "report/svg.hpp"

namespace apsolve::report_detail {

namespace {

constexpr double kColumn = 190, kRow = 56, kTop = 70, kLeft = 70, kRadius = 17;

std::string chain_svg(const Model& model, const PolicyGraph& g) {
  const std::uint32_t L = model.period();
  // One row per reached state, in model order, so that a state keeps its row across phases.
  std::map<std::uint32_t, std::uint32_t> state_row;
  for (const PolicyGraph::Node& n : g.nodes) state_row.emplace(n.state, 0);
  std::uint32_t rows = 0;
  for (auto& [state, r] : state_row) r = rows++;
  std::vector<std::uint32_t> row(g.nodes.size(), 0);
  for (std::size_t n = 0; n < g.nodes.size(); ++n) row[n] = state_row[g.nodes[n].state];
  std::uint32_t wraps = 0;  // edges back to phase 0: each gets its own lane below the rows
  for (const PolicyGraph::Edge& e : g.edges) wraps += g.nodes[e.to].phase <= g.nodes[e.from].phase && e.from != e.to;
  const double width = kLeft * 2 + kColumn * (L - 1) + 60, lanes = kTop + kRow * rows;
  const double height = lanes + 14.0 * wraps + 30;
  std::uint32_t lane = 0;
  auto x = [&](std::size_t n) { return kLeft + kColumn * g.nodes[n].phase; };
  auto y = [&](std::size_t n) { return kTop + kRow * row[n] + kRow / 2; };
  std::string out = fmt::format(
      "<svg class=\"chain\" viewBox=\"0 0 {0} {1}\" width=\"{0}\" height=\"{1}\" role=\"img\" "
      "aria-label=\"reached chain\" xmlns=\"http://www.w3.org/2000/svg\">\n"
      "<defs><marker id=\"arrow\" viewBox=\"0 0 10 10\" refX=\"10\" refY=\"5\" markerWidth=\"7\" "
      "markerHeight=\"7\" orient=\"auto-start-reverse\"><path d=\"M0 0 L10 5 L0 10 z\" class=\"arrowhead\"/></marker></defs>\n",
      coord(width), coord(height));
  for (std::uint32_t t = 0; t < L; ++t)
    out += fmt::format("<text class=\"phasehead\" x=\"{}\" y=\"30\" text-anchor=\"middle\">phase t={}</text>\n",
                       coord(kLeft + kColumn * t), t);
  const bool labelled = g.edges.size() <= 40;
  for (const PolicyGraph::Edge& e : g.edges) {
    const double x1 = x(e.from), y1 = y(e.from), x2 = x(e.to), y2 = y(e.to);
    std::string d, label;
    double lx = 0, ly = 0;
    if (e.from == e.to) {  // a self-loop (L = 1): a small loop above the node
      d = fmt::format("M{} {} C{} {} {} {} {} {}", coord(x1 - 8), coord(y1 - kRadius + 2), coord(x1 - 30),
                      coord(y1 - 55), coord(x1 + 30), coord(y1 - 55), coord(x1 + 8), coord(y1 - kRadius + 2));
      lx = x1 + 22, ly = y1 - 42;
    } else if (x2 > x1) {  // to the next phase
      const double dx = x2 - x1, dy = y2 - y1, len = std::sqrt(dx * dx + dy * dy);
      const double ax = x1 + dx / len * kRadius, ay = y1 + dy / len * kRadius;
      const double bx = x2 - dx / len * (kRadius + 1), by = y2 - dy / len * (kRadius + 1);
      d = fmt::format("M{} {} L{} {}", coord(ax), coord(ay), coord(bx), coord(by));
      lx = ax + (bx - ax) * 0.35, ly = ay + (by - ay) * 0.35 - 4;
    } else {  // back to phase 0 (or within the one column of L = 1): out to the right, along
              // the bottom below every row, and in from the left
      const double bottom = lanes + 14.0 * ++lane;
      d = fmt::format("M{} {} C{} {} {} {} {} {} L{} {} C{} {} {} {} {} {}", coord(x1 + kRadius), coord(y1),
                      coord(x1 + 45), coord(y1), coord(x1 + 45), coord(bottom), coord(x1), coord(bottom),
                      coord(x2), coord(bottom), coord(x2 - 45), coord(bottom), coord(x2 - 45), coord(y2),
                      coord(x2 - kRadius - 1), coord(y2));
      lx = (x1 + x2) / 2, ly = bottom - 4;
    }
    std::string tip;
    for (const auto& l : e.labels) tip += (tip.empty() ? "" : "; ") + l;
    out += fmt::format("<path class=\"edge\" d=\"{}\" marker-end=\"url(#arrow)\"><title>{} (t={}) → {} (t={}): {}</title></path>\n",
                       d, esc(model.states[g.nodes[e.from].state]), g.nodes[e.from].phase,
                       esc(model.states[g.nodes[e.to].state]), g.nodes[e.to].phase, esc(tip));
    if (labelled)
      out += fmt::format("<text class=\"elabel\" x=\"{}\" y=\"{}\">{}</text>\n", coord(lx), coord(ly),
                         esc(shorten(tip, 28)));
  }
  for (std::size_t n = 0; n < g.nodes.size(); ++n)
    out += fmt::format("<g class=\"node\"><circle class=\"mark\" cx=\"{0}\" cy=\"{1}\" r=\"{2}\"/>"
                       "<text x=\"{0}\" y=\"{3}\" text-anchor=\"middle\">{4}</text><title>{5} at phase {6}</title></g>\n",
                       coord(x(n)), coord(y(n)), coord(kRadius), coord(y(n) + 4),
                       esc(shorten(model.states[g.nodes[n].state], 6)), esc(model.states[g.nodes[n].state]),
                       g.nodes[n].phase);
  return out + "</svg>\n";
}

}  // namespace

std::string chain_section(const Model& model, const Solution& solution, const ReportOptions& options) {
  const Schedule& sc = model.schedule;
  const std::uint64_t nodes = TableLayout(sc, model.num_states()).entries();  // (phase, state, fixed part)
  std::string out = "<section id=\"chain\">\n<h2>The chain the policy induces</h2>\n";
  if (nodes > options.chain_search_nodes)
    return out + fmt::format("<p class=\"note\">Not drawn: {} (phase, state, fixed part) nodes is more than the "
                             "{} the report searches; <code>apsolve MODEL --reachable</code> counts them.</p>\n</section>\n",
                             nodes, options.chain_search_nodes);
  Reachability reach;
  PolicyGraph g;
  try {  // a memory limit refuses the search or the graph: the page says so, and goes on
    reach = reachable_states(model, solution.policy, options.memory_limit);
    g = policy_graph(model, solution.policy, reach);
  } catch (const ResourceError& e) {
    return out + fmt::format("<p class=\"note\">Not drawn: {}</p>\n</section>\n", esc(e.what()));
  }
  out += fmt::format("<p>From the initial distribution the policy reaches {} of {} states ({} of {} "
                     "(phase, state, fixed part) nodes).</p>\n",
                     reach.states_reached(), model.num_states(), reach.nodes_reached, reach.nodes);
  if (g.nodes.size() > options.chain_nodes || g.edges.size() > options.chain_edges)
    return out + fmt::format("<p class=\"note\">Not drawn: {} (phase, state) nodes and {} edges are more than "
                             "the {} and {} a readable drawing holds; <code>--dot</code> writes the graph.</p>\n</section>\n",
                             g.nodes.size(), g.edges.size(), options.chain_nodes, options.chain_edges);
  out += "<p>Nodes are (state, phase) pairs, columns the phases; an edge is labelled with the executed "
         "action and its probability (hover for all).</p>\n<div class=\"scroll\">" + chain_svg(model, g) + "</div>\n";
  return out + "</section>\n";
}

}  // namespace apsolve::report_detail
