// The scenario files of the SUMO task and the junction layout read back from SUMO: the
// 2x2 grid network (paper: netgenerate; sumo_rl: netconvert, sumo_rl_net.cpp), the four
// signalised junctions in factor order with the signal string of each light setting, and the
// demand (paper: one flow per road end; sumo_rl: SUMO-RL's four through flows).
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "apsolve/apac/sumo_task.hpp"

namespace apsolve::apac::sumo {

// Vehicle length + minimum gap of the one vehicle type in the route file: the road space one
// vehicle takes in the density lane_vehicles / (lane_length / kVehicleSpace).
inline constexpr double kVehicleLength = 5.0;
inline constexpr double kMinGap = 2.5;
inline constexpr double kVehicleSpace = kVehicleLength + kMinGap;

struct JunctionLayout {
  std::string id;
  double x = 0.0, y = 0.0;
  std::vector<std::string> lanes;     // incoming lanes in signal (link) order, each once
  std::vector<std::string> edges;     // the edge of each
  std::vector<double> capacity;       // vehicles that fit on each: length / kVehicleSpace
  std::array<std::string, 4> states;  // signal string of light setting 0..3
};

struct Demand {
  std::vector<std::string> entries;                      // edges starting at a road end
  std::vector<std::vector<std::vector<std::string>>> routes;  // per entry: routes (edge lists)
};

// Writes the scenario's network into `dir` (paper: netgenerate; sumo_rl: its description and
// netconvert); returns the network file. Throws std::runtime_error with the tool's log when
// it fails.
std::string generate_network(const SumoTaskOptions& options, const std::string& dir);
std::string generate_sumo_rl_network(const SumoTaskOptions& options, const std::string& dir);

// Reads the junctions from the connected, active SUMO: exactly four traffic lights on a 2x2
// grid, returned top-left, top-right, bottom-left, bottom-right. The settings: paper, the
// north-south / east-west greens built from the links; sumo_rl, the 4 green phases of the
// network's program in its order (as SUMO-RL's build_phases). Throws std::runtime_error for
// any other network.
std::array<JunctionLayout, 4> read_junctions(double grid_length, SumoScenario scenario);

// Routes from every road end to every other road end but its own (SUMO's findRoute on the
// active connection).
Demand read_demand(double grid_length);

// Writes the route file: per entry a flow with `probability` per second over a uniform route
// distribution. Returns its path.
std::string write_routes(const Demand& demand, double probability, const std::string& dir);

// sumo_rl: SUMO-RL's four through flows (each row eastwards, each column southwards),
// `probability` per second each. Returns the route file's path.
std::string write_sumo_rl_routes(double probability, const std::string& dir);

}  // namespace apsolve::apac::sumo
