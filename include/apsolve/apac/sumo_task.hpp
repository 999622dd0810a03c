// The traffic-light task of the paper's Section 6.1 (Figure 4): a 2x2 grid of signalised
// junctions simulated by SUMO. Each junction is one discrete action factor with 4 light
// settings, (north-south green/red) x (east-west green/red); the persistences are
// (2, 3, 3, 2) in the order top-left, top-right, bottom-left, bottom-right. One step is one
// decision, held for decision_seconds simulated seconds (3 s, with a 2 s yellow, as in the
// authors' public code, so factor k's minimum green is 3 c_k s); the reward is min over
// junctions of 1 / (waiting time at the junction) at the decision.
// docs/sumo-task.md states every definition, the generated files and the measured speed.
//
// Two scenarios (SumoTaskOptions::scenario): `paper`, the paper's text read literally, and
// `sumo_rl`, the authors' public code's: SUMO-RL's 2x2grid network (generated here), its four
// through flows, protected green phases, a 120 s warm-up and minimum greens of 3 c_k s.
//
// Every instance runs its own `sumo` process, driven over TraCI (libtraci), so any number
// of instances may live in one process (the trainer's training and evaluation envs).
#pragma once
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "apsolve/apac/env.hpp"

namespace apsolve::apac {

// paper: the paper's Section 6.1 as docs/sumo-task.md reads it (netgenerate's grid, 8 road
// ends each emitting 0.1 vehicles/s to 7 destinations, settings = the 2x2 north-south /
// east-west greens). sumo_rl: SUMO-RL's `2x2grid` (LucasAlegre/sumo-rl), which the authors'
// envs/ap_sumo2x2grid.py loads: the same 150 m grid with 12 links per junction, 4 through
// flows of 0.1 vehicles/s, settings = its 4 protected green phases; docs/sumo-task.md gives
// every value and its source.
enum class SumoScenario { paper, sumo_rl };

// "paper" or "sumo-rl"; throws std::invalid_argument for anything else.
SumoScenario parse_sumo_scenario(const std::string& name);
const char* sumo_scenario_name(SumoScenario scenario);

struct SumoTaskOptions {
  SumoScenario scenario = SumoScenario::paper;
  // c_k in factor order: top-left, top-right, bottom-left, bottom-right junction.
  std::array<std::uint32_t, 4> persistence{2, 3, 3, 2};
  double arrival_probability = 0.1;   // per second and road end (paper) or flow (sumo_rl)
  std::uint32_t episode_steps = 1000;  // max_episode_steps(): decisions per episode
  std::uint32_t decision_seconds = 3;  // simulated seconds per step (1 before issue 19)
  std::uint32_t yellow_seconds = 2;    // a green -> red change shows yellow this long (0: none)
  // A change of junction k's setting is refused until min_green_seconds[k] seconds (its
  // yellow included) have passed since its last change, as in SUMO-RL's set_next_phase.
  // Unset: none (paper); decision_seconds * c_k (sumo_rl: the authors' min_green).
  std::optional<std::array<std::uint32_t, 4>> min_green_seconds;
  // Observed elapsed time = min(1, seconds / this). Unset: 60 (paper); 30 (sumo_rl: the
  // authors' max_green, which SUMO-RL uses for nothing else; it does not force a change).
  std::optional<double> elapsed_normaliser;
  // Seconds simulated at reset on the network's own fixed program before the first
  // observation. Unset: 0 (paper); 120 (sumo_rl: the authors' time_to_load_vehicles).
  std::optional<std::uint32_t> warmup_seconds;
  std::uint32_t initial_setting = 1;   // paper: light setting at reset (1: north-south green)
  double grid_length = 150.0;          // metres between junctions and to each road end
  std::uint32_t lanes = 2;             // lanes per direction: 8 incoming lanes (sumo_rl: 2 only)
  double time_to_teleport = -1.0;      // SUMO's --time-to-teleport (negative: never)
  // The binaries; empty: the ones CMake found, else `sumo` / `netgenerate` / `netconvert` on
  // PATH.
  std::string sumo_binary;
  std::string netgenerate_binary;
  std::string netconvert_binary;
  // Where the network, route and log files go; empty: a fresh directory under the system's
  // temporary directory, removed with the task. A given directory is left in place; give
  // each live instance its own (the files are rewritten).
  std::string work_dir;
};

// What make_sumo_task returns, behind Env: read-only diagnostics for tests and logs.
class SumoTask : public Env {
public:
  static constexpr std::uint32_t kJunctions = 4;
  static constexpr std::uint32_t kSettings = 4;        // 2^2 light settings per junction
  static constexpr std::uint32_t kLanesObserved = 8;   // incoming lanes per junction
  static constexpr std::uint32_t kJunctionObservation = kSettings + 1 + 2 * kLanesObserved;

  virtual double simulation_time() const = 0;             // seconds since reset
  virtual std::uint32_t vehicles_in_network() const = 0;  // vehicles currently driving
  virtual const std::string& junction_id(std::uint32_t factor) const = 0;  // SUMO's id
  virtual std::uint32_t light_setting(std::uint32_t factor) const = 0;  // chosen setting
  virtual const std::string& signal_state(std::uint32_t factor) const = 0;  // shown now
  virtual std::string signal_in_sumo(std::uint32_t factor) const = 0;  // asked of SUMO
  virtual double junction_waiting_time(std::uint32_t factor) const = 0;  // seconds
  virtual std::uint32_t light_elapsed(std::uint32_t factor) const = 0;  // s since its change
  // Vehicles inserted per flow id since reset (the warm-up's left out).
  virtual const std::map<std::string, std::uint64_t>& departures() const = 0;
  virtual SumoScenario scenario() const = 0;
  virtual const std::string& work_dir() const = 0;
  virtual int sumo_pid() const = 0;  // this instance's `sumo` process
};

// Generates the network and demand, starts SUMO and checks the junctions. Throws
// std::invalid_argument for bad options and std::runtime_error (quoting SUMO's log) when a
// binary is missing or SUMO fails. The result is a SumoTask.
std::unique_ptr<Env> make_sumo_task(const SumoTaskOptions& options = {});

}  // namespace apsolve::apac
