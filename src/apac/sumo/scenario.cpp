#include "scenario.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <libsumo/libtraci.h>

#include "process.hpp"

#ifndef APSOLVE_NETGENERATE_BINARY
#define APSOLVE_NETGENERATE_BINARY "netgenerate"
#endif

namespace apsolve::apac::sumo {

namespace {

using libtraci::Lane;
using libtraci::TrafficLight;

bool is_green(char c) { return c == 'G' || c == 'g'; }

double distance(const libsumo::TraCIPosition& a, const libsumo::TraCIPosition& b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}

// Whether traffic on `lane` runs north-south: its last segment (into the junction) is
// steeper than 45 degrees.
bool north_south(const std::string& lane) {
  const auto& p = Lane::getShape(lane).value;
  if (p.size() < 2) throw std::runtime_error(fmt::format("lane {} has no shape", lane));
  const auto& a = p[p.size() - 2];
  const auto& b = p.back();
  return std::abs(b.y - a.y) > std::abs(b.x - a.x);
}

// sumo_rl: the program's green phases (no yellow, not all red), as SUMO-RL's build_phases.
std::array<std::string, 4> program_greens(const std::string& id,
                                          const libsumo::TraCILogic& logic) {
  std::vector<std::string> greens;
  for (const auto& phase : logic.phases) {
    const std::string& s = phase->state;
    if (s.find('y') == std::string::npos && s.find_first_of("Gg") != std::string::npos)
      greens.push_back(s);
  }
  if (greens.size() != 4)
    throw std::runtime_error(fmt::format("traffic light {}: {} green phases, expected 4", id,
                                         greens.size()));
  return {greens[0], greens[1], greens[2], greens[3]};
}

JunctionLayout read_junction(const std::string& id, SumoScenario scenario) {
  JunctionLayout j;
  j.id = id;
  const auto pos = libtraci::Junction::getPosition(id);
  j.x = pos.x;
  j.y = pos.y;
  const auto links = TrafficLight::getControlledLinks(id);
  const auto logics = TrafficLight::getAllProgramLogics(id);
  if (links.empty() || logics.empty())
    throw std::runtime_error(fmt::format("traffic light {} controls nothing", id));
  std::array<std::string, 4> states;
  for (auto& s : states) s.assign(links.size(), 'r');
  std::array<bool, 2> seen{};  // a north-south link, an east-west link
  for (std::size_t l = 0; l < links.size(); ++l) {
    if (links[l].empty()) continue;  // an unused index stays red
    const std::string& lane = links[l].front().fromLane;
    if (std::find(j.lanes.begin(), j.lanes.end(), lane) == j.lanes.end()) {
      j.lanes.push_back(lane);
      j.edges.push_back(Lane::getEdgeID(lane));
      j.capacity.push_back(Lane::getLength(lane) / kVehicleSpace);
    }
    // The default program's green for this link: 'G' for through and right turns, 'g' for
    // left turns, which yield to oncoming traffic.
    char green = 'g';
    for (const auto& phase : logics.front().phases)
      if (l < phase->state.size() && is_green(phase->state[l])) {
        green = phase->state[l];
        break;
      }
    const bool ns = north_south(lane);
    seen[ns ? 0 : 1] = true;
    // Setting s: bit 0 north-south green, bit 1 east-west green. With both green every link
    // is 'g': vehicles yield as at an unsignalised priority junction, SUMO's right-of-way.
    for (std::uint32_t s = 1; s < 4; ++s)
      if ((ns && (s & 1)) || (!ns && (s & 2))) states[s][l] = s == 3 ? 'g' : green;
  }
  if (!seen[0] || !seen[1] || j.lanes.size() > SumoTask::kLanesObserved)
    throw std::runtime_error(fmt::format(
        "junction {}: not a 4-way junction with at most {} incoming lanes ({} lanes)", id,
        SumoTask::kLanesObserved, j.lanes.size()));
  j.states = scenario == SumoScenario::sumo_rl ? program_greens(id, logics.front()) : states;
  return j;
}

}  // namespace

std::string generate_network(const SumoTaskOptions& o, const std::string& dir) {
  if (o.scenario == SumoScenario::sumo_rl) return generate_sumo_rl_network(o, dir);
  const std::string net = dir + "/grid.net.xml";
  const std::string log = dir + "/netgenerate.log";
  const std::string binary = o.netgenerate_binary.empty() ? APSOLVE_NETGENERATE_BINARY
                                                          : o.netgenerate_binary;
  const std::string length = fmt::format("{}", o.grid_length);
  // --tls.guess alone skips junctions of low-speed single-lane roads; threshold 0 signalises
  // every junction. --grid.attach-length adds the road ends that make the junctions 4-way.
  const std::vector<std::string> args{
      "--grid", "--grid.number", "2", "--grid.length", length, "--grid.attach-length", length,
      "--default.lanenumber", std::to_string(o.lanes), "--no-turnarounds", "true",
      "--tls.guess", "true", "--tls.guess.threshold", "0", "--seed", "0",
      "--output-file", net};
  run_program(binary, args, log);
  return net;
}

std::array<JunctionLayout, 4> read_junctions(double grid_length, SumoScenario scenario) {
  const auto ids = TrafficLight::getIDList();
  if (ids.size() != 4)
    throw std::runtime_error(fmt::format("{} traffic lights, expected 4", ids.size()));
  std::array<JunctionLayout, 4> js;
  for (std::size_t i = 0; i < 4; ++i) js[i] = read_junction(ids[i], scenario);
  // Top row first (larger y), left to right: the factor order of the persistence vector.
  std::sort(js.begin(), js.end(), [](const auto& a, const auto& b) {
    return a.y != b.y ? a.y > b.y : a.x < b.x;
  });
  const double tol = grid_length * 0.1;
  const bool grid = std::abs(js[0].y - js[1].y) < tol && std::abs(js[2].y - js[3].y) < tol &&
                    std::abs(js[0].x - js[2].x) < tol && std::abs(js[1].x - js[3].x) < tol &&
                    js[0].y - js[2].y > tol && js[1].x - js[0].x > tol;
  if (!grid) throw std::runtime_error("the traffic lights do not form a 2x2 grid");
  return js;
}

Demand read_demand(double grid_length) {
  // Road ends: edges into a junction that leave none (entries), and the converse (exits).
  std::map<std::string, std::string> in, out;  // edge -> one of its lanes
  for (const auto& id : TrafficLight::getIDList())
    for (const auto& link : TrafficLight::getControlledLinks(id))
      for (const auto& l : link) {
        in.emplace(Lane::getEdgeID(l.fromLane), l.fromLane);
        out.emplace(Lane::getEdgeID(l.toLane), l.toLane);
      }
  std::vector<std::pair<std::string, std::string>> entries, exits;
  for (const auto& e : in)
    if (!out.contains(e.first)) entries.push_back(e);
  for (const auto& e : out)
    if (!in.contains(e.first)) exits.push_back(e);
  if (entries.size() != 8 || exits.size() != 8)
    throw std::runtime_error(fmt::format("{} entry and {} exit roads, expected 8 and 8",
                                         entries.size(), exits.size()));
  Demand d;
  for (const auto& [edge, lane] : entries) {
    const auto start = Lane::getShape(lane).value.front();
    std::vector<std::vector<std::string>> routes;
    for (const auto& [exit_edge, exit_lane] : exits) {
      // The exit of the entry's own road starts where the entry ends: a U-turn, left out.
      if (distance(start, Lane::getShape(exit_lane).value.back()) < grid_length / 2) continue;
      auto stage = libtraci::Simulation::findRoute(edge, exit_edge);
      if (stage.edges.empty())
        throw std::runtime_error(fmt::format("no route from {} to {}", edge, exit_edge));
      routes.push_back(std::move(stage.edges));
    }
    if (routes.size() != 7)
      throw std::runtime_error(fmt::format("{} destinations from {}, expected 7", routes.size(),
                                           edge));
    d.entries.push_back(edge);
    d.routes.push_back(std::move(routes));
  }
  return d;
}

std::string write_routes(const Demand& d, double probability, const std::string& dir) {
  const std::string path = dir + "/grid.rou.xml";
  std::ofstream f(path);
  f << "<routes>\n"
    << fmt::format("  <vType id=\"car\" length=\"{}\" minGap=\"{}\"/>\n", kVehicleLength,
                   kMinGap);
  for (std::size_t i = 0; i < d.entries.size(); ++i) {
    const std::string& e = d.entries[i];
    f << fmt::format("  <routeDistribution id=\"from_{}\">\n", e);
    for (const auto& r : d.routes[i])
      f << fmt::format("    <route id=\"{}_to_{}\" edges=\"{}\" probability=\"1\"/>\n", e,
                       r.back(), fmt::join(r, " "));
    f << "  </routeDistribution>\n";
  }
  // A Bernoulli(probability) departure every second on every entry road, for as long as any
  // episode runs; SUMO's --seed drives the draws and the destinations.
  for (const auto& e : d.entries)
    f << fmt::format("  <flow id=\"{0}\" type=\"car\" route=\"from_{0}\" begin=\"0\" "
                     "end=\"1000000\" probability=\"{1}\" departLane=\"best\" "
                     "departSpeed=\"max\"/>\n",
                     e, probability);
  f << "</routes>\n";
  if (!f) throw std::runtime_error(fmt::format("SUMO task: cannot write {}", path));
  return path;
}

}  // namespace apsolve::apac::sumo
