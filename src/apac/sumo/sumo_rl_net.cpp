// The sumo_rl scenario's files: SUMO-RL's 2x2grid network rebuilt from a node, edge,
// connection and signal-program description (netconvert), and its four through flows.
// docs/sumo-task.md ("The sumo-rl scenario") gives each value's source.
#include <array>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "process.hpp"
#include "scenario.hpp"

#ifndef APSOLVE_NETCONVERT_BINARY
#define APSOLVE_NETCONVERT_BINARY "netconvert"
#endif

namespace apsolve::apac::sumo {

namespace {

struct Node {
  std::string id;
  double x, y;
  bool signal;
};

struct Edge {
  std::string id;
  const Node* from;
  const Node* to;
};

// SUMO-RL's ids: nodes numbered as on a 4-column grid (top row 0-3, bottom row 4-7, road ends
// 9, 10 below and 17, 18 above), junctions 1, 2, 5, 6; edge h<row><segment> runs west
// (-h east), v<column><segment> north (-v south), segments counted west to east and north
// to south.
struct Grid {
  std::vector<Node> nodes;
  std::vector<Edge> edges;

  explicit Grid(double L) {
    nodes.reserve(12);
    const auto add = [&](const char* id, double col, double row, bool signal) {
      nodes.push_back({id, L * col, L * row, signal});
      return &nodes.back();
    };
    // Columns at L, 2L, 3L, 4L (x) and rows at 2L .. 5L (y): the 150 m grid at x 150-600,
    // y 300-750 of SUMO-RL's file.
    const std::array<const Node*, 4> top{add("0", 1, 4, false), add("1", 2, 4, true),
                                         add("2", 3, 4, true), add("3", 4, 4, false)};
    const std::array<const Node*, 4> bottom{add("4", 1, 3, false), add("5", 2, 3, true),
                                            add("6", 3, 3, true), add("7", 4, 3, false)};
    const std::array<const Node*, 4> left{add("17", 2, 5, false), top[1], bottom[1],
                                          add("9", 2, 2, false)};
    const std::array<const Node*, 4> right{add("18", 3, 5, false), top[2], bottom[2],
                                           add("10", 3, 2, false)};
    const auto line = [&](char axis, int number, const std::array<const Node*, 4>& n) {
      for (int s = 0; s < 3; ++s) {
        const std::string name = fmt::format("{}{}{}", axis, number, s + 1);
        edges.push_back({"-" + name, n[s], n[s + 1]});  // east- or southbound
        edges.push_back({name, n[s + 1], n[s]});
      }
    };
    line('h', 1, top);
    line('h', 2, bottom);
    line('v', 1, left);
    line('v', 2, right);
  }
};

// > 0: a left turn from a->j into j->b, < 0 right, 0 straight on.
double turn(const Node& a, const Node& j, const Node& b) {
  return (j.x - a.x) * (b.y - j.y) - (j.y - a.y) * (b.x - j.x);
}

// The authors' green phases (envs/ap_sumo2x2grid.py:35-42), 32 s each with a 2 s yellow:
// north-south through and right, north-south left, east-west through and right, east-west
// left. Links per junction: north, east, south, west approach, each right, through, left.
constexpr std::array<const char*, 4> kGreens{"GGrrrrGGrrrr", "rrGrrrrrGrrr", "rrrGGrrrrGGr",
                                             "rrrrrGrrrrrG"};

void write(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  if (!f) throw std::runtime_error(fmt::format("SUMO task: cannot write {}", path));
}

}  // namespace

std::string generate_sumo_rl_network(const SumoTaskOptions& o, const std::string& dir) {
  const Grid g(o.grid_length);
  std::string nod = "<nodes>\n", edg = "<edges>\n", con = "<connections>\n",
              tll = "<tlLogics>\n";
  for (const auto& n : g.nodes)
    nod += fmt::format("  <node id=\"{}\" x=\"{}\" y=\"{}\" type=\"{}\"/>\n", n.id, n.x, n.y,
                       n.signal ? "traffic_light" : "dead_end");
  // Two lanes of 13.89 m/s (50 km/h), priority 1, as every edge of SUMO-RL's file.
  for (const auto& e : g.edges)
    edg += fmt::format("  <edge id=\"{}\" from=\"{}\" to=\"{}\" numLanes=\"2\" speed=\"13.89\" "
                       "priority=\"1\"/>\n",
                       e.id, e.from->id, e.to->id);
  // Right turn and straight on from lane 0 into lane 0, left turn from lane 1 into lane 1.
  for (const auto& in : g.edges) {
    if (!in.to->signal) continue;
    for (const auto& out : g.edges) {
      if (out.from != in.to || out.to == in.from) continue;
      const int lane = turn(*in.from, *in.to, *out.to) > 0 ? 1 : 0;
      con += fmt::format("  <connection from=\"{}\" to=\"{}\" fromLane=\"{}\" toLane=\"{}\"/>\n",
                         in.id, out.id, lane, lane);
    }
  }
  for (const auto& n : g.nodes) {
    if (!n.signal) continue;
    tll += fmt::format("  <tlLogic id=\"{}\" type=\"static\" programID=\"0\" offset=\"0\">\n",
                       n.id);
    for (const char* green : kGreens) {
      std::string yellow = green;
      for (char& c : yellow) c = c == 'G' ? 'y' : c;
      tll += fmt::format("    <phase duration=\"32\" state=\"{}\"/>\n"
                         "    <phase duration=\"2\" state=\"{}\"/>\n",
                         green, yellow);
    }
    tll += "  </tlLogic>\n";
  }
  write(dir + "/grid.nod.xml", nod + "</nodes>\n");
  write(dir + "/grid.edg.xml", edg + "</edges>\n");
  write(dir + "/grid.con.xml", con + "</connections>\n");
  write(dir + "/grid.tll.xml", tll + "</tlLogics>\n");

  const std::string net = dir + "/grid.net.xml";
  const std::string log = dir + "/netconvert.log";
  const std::string binary =
      o.netconvert_binary.empty() ? APSOLVE_NETCONVERT_BINARY : o.netconvert_binary;
  // The processing options recorded in SUMO-RL's file (no turnarounds, no corner detail, no
  // rectangular lane cut, offsets as given); lanes 3.3 m apart and 1.5 m junction corners
  // reproduce its lane shapes, which SUMO 0.32 drew with 3.2 m lanes and 0.1 m gaps; no
  // turn-speed limit, as its internal lanes all allow 13.89 m/s.
  const std::vector<std::string> args{
      "--node-files", dir + "/grid.nod.xml", "--edge-files", dir + "/grid.edg.xml",
      "--connection-files", dir + "/grid.con.xml", "--tllogic-files", dir + "/grid.tll.xml",
      "--no-turnarounds", "true", "--junctions.corner-detail", "0",
      "--rectangular-lane-cut", "false", "--offset.disable-normalization", "true",
      "--default.lanewidth", "3.3", "--default.junctions.radius", "1.5",
      "--junctions.limit-turn-speed", "-1", "--xml-validation", "never",
      "--output-file", net};
  run_program(binary, args, log);
  return net;
}

std::string write_sumo_rl_routes(double probability, const std::string& dir) {
  // SUMO-RL's 2x2.rou.xml: one flow along each row eastwards and each column southwards,
  // SUMO's default vehicle type; `end` past any episode (theirs: 100000 s).
  static constexpr std::array<std::array<const char*, 2>, 4> kFlows{
      {{"-h11", "-h13"}, {"-h21", "-h23"}, {"-v11", "-v13"}, {"-v21", "-v23"}}};
  std::string text = "<routes>\n";
  for (std::size_t i = 0; i < kFlows.size(); ++i)
    text += fmt::format("  <flow id=\"flow_{}\" from=\"{}\" to=\"{}\" begin=\"0\" end=\"1000000\" "
                        "probability=\"{}\" departSpeed=\"max\" departPos=\"base\" "
                        "departLane=\"best\"/>\n",
                        i + 1, kFlows[i][0], kFlows[i][1], probability);
  const std::string path = dir + "/grid.rou.xml";
  write(path, text + "</routes>\n");
  return path;
}

}  // namespace apsolve::apac::sumo
