// The SUMO 2x2-grid task as an Env: light settings in, lane densities and waiting times out.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>
#include <stdexcept>
#include <unordered_map>

#include <fmt/format.h>
#include <libsumo/libtraci.h>

#include "apsolve/apac/sumo_task.hpp"
#include "process.hpp"
#include "scenario.hpp"

#ifndef APSOLVE_SUMO_BINARY
#define APSOLVE_SUMO_BINARY "sumo"
#endif

namespace apsolve::apac {

namespace {

using sumo::JunctionLayout;
using sumo::SumoServer;
namespace fs = std::filesystem;

bool is_green(char c) { return c == 'G' || c == 'g'; }

// The signal a junction shows next, given what it shows and the chosen setting's string.
// A green about to turn red shows yellow for `yellow` seconds first (`left` counts them);
// meanwhile links turning green stay red, so that the two never overlap. A yellow link whose
// green is chosen again returns to green at once.
std::string next_signal(const std::string& shown, const std::string& target,
                        std::uint32_t& left, std::uint32_t yellow) {
  if (yellow == 0) return target;
  std::string out = shown;
  bool new_yellow = false;
  for (std::size_t l = 0; l < out.size(); ++l) {
    if (target[l] == 'r' && is_green(shown[l])) {
      out[l] = 'y';
      new_yellow = true;
    } else if (target[l] != 'r' && shown[l] != 'r') {
      out[l] = target[l];  // green stays green (G <-> g), a cancelled yellow turns green
    }
  }
  if (new_yellow) left = yellow;
  if (left > 0) return out;  // clearing: red stays red, yellow stays yellow
  return target;
}

struct Junction {
  JunctionLayout layout;
  std::uint32_t setting = 0;
  std::uint32_t elapsed = 0;      // seconds since `setting` was chosen
  std::uint32_t yellow_left = 0;  // seconds of yellow still to show
  std::string shown;              // the signal SUMO shows
  std::vector<double> vehicles, halting;
  double waiting = 0.0;
};

bool is_sumo_rl(const SumoTaskOptions& o) { return o.scenario == SumoScenario::sumo_rl; }

// SUMO-RL's waiting time of a junction (traffic_signal.py's get_waiting_time in the version of
// the authors' API): each vehicle's accumulated waiting time, of which the part already
// booked to its earlier edges is subtracted, summed over the vehicles on the junction's
// incoming lanes. Booked at decisions only, as there.
class WaitingBook {
public:
  void clear() { booked_.clear(); }
  double add(const std::string& vehicle, const std::string& edge, double accumulated) {
    auto& edges = booked_[vehicle];
    double earlier = 0.0;
    for (const auto& [e, w] : edges)
      if (e != edge) earlier += w;
    return edges[edge] = accumulated - earlier;
  }

private:
  std::map<std::string, std::map<std::string, double>> booked_;
};

std::vector<ActionFactor> factors_of(const SumoTaskOptions& o) {
  static constexpr const char* kPlace[] = {"top-left", "top-right", "bottom-left",
                                           "bottom-right"};
  std::vector<ActionFactor> f;
  for (std::uint32_t k = 0; k < 4; ++k)
    f.push_back({kPlace[k], SumoTask::kSettings, o.persistence[k]});
  return f;
}

}  // namespace

SumoScenario parse_sumo_scenario(const std::string& name) {
  if (name == "paper") return SumoScenario::paper;
  if (name == "sumo-rl") return SumoScenario::sumo_rl;
  throw std::invalid_argument(
      fmt::format("unknown SUMO scenario '{}' (paper, sumo-rl)", name));
}

const char* sumo_scenario_name(SumoScenario scenario) {
  return scenario == SumoScenario::sumo_rl ? "sumo-rl" : "paper";
}

namespace {

void check(const SumoTaskOptions& o) {
  const auto bad = [](const std::string& what) {
    throw std::invalid_argument("SUMO task: " + what);
  };
  if (!(o.arrival_probability > 0.0 && o.arrival_probability <= 1.0))
    bad("arrival_probability must lie in (0, 1]");
  if (o.episode_steps == 0) bad("episode_steps must be positive");
  if (o.decision_seconds == 0 || o.decision_seconds > 3600)
    bad("decision_seconds must be 1..3600");
  if (o.yellow_seconds > 3600) bad("yellow_seconds must be 0..3600");
  if (o.elapsed_normaliser && !(*o.elapsed_normaliser > 0.0))
    bad("elapsed_normaliser must be positive");
  if (o.min_green_seconds)
    for (auto m : *o.min_green_seconds)
      if (m > 3600) bad("min_green_seconds must be 0..3600");
  if (o.warmup_seconds && *o.warmup_seconds > 100000) bad("warmup_seconds must be 0..100000");
  if (is_sumo_rl(o) && o.lanes != 2) bad("the sumo-rl scenario has 2 lanes per direction");
  if (o.initial_setting >= SumoTask::kSettings) bad("initial_setting must be 0..3");
  if (!(o.grid_length >= 20.0 && o.grid_length <= 10000.0)) bad("grid_length outside [20, 10000]");
  if (o.lanes < 1 || o.lanes > 2) bad("lanes must be 1 or 2 (8 observed lanes per junction)");
}

// The task's directory; removed at the end when it made it.
struct WorkDir {
  std::string path;
  bool owned = false;
  explicit WorkDir(const std::string& given) : path(given) {
    if (!path.empty()) {
      fs::create_directories(path);
      return;
    }
    std::string tmpl = (fs::temp_directory_path() / "apsolve-sumo-XXXXXX").string();
    if (!::mkdtemp(tmpl.data()))
      throw std::runtime_error("SUMO task: cannot create a temporary directory");
    path = tmpl;
    owned = true;
  }
  ~WorkDir() {
    std::error_code ec;
    if (owned) fs::remove_all(path, ec);
  }
};

class SumoGridTask final : public SumoTask {
public:
  explicit SumoGridTask(const SumoTaskOptions& o)
      : options_((check(o), o)), space_(factors_of(o)), dir_(o.work_dir) {
    // The scenario's defaults for what is unset (sumo_task.hpp, docs/sumo-task.md).
    const bool rl = is_sumo_rl(o);
    for (std::size_t k = 0; k < 4; ++k)
      min_green_[k] = o.min_green_seconds ? (*o.min_green_seconds)[k]
                      : rl                ? o.decision_seconds * o.persistence[k]
                                          : 0;
    elapsed_normaliser_ = o.elapsed_normaliser.value_or(rl ? 30.0 : 60.0);
    warmup_ = o.warmup_seconds.value_or(rl ? 120 : 0);
    net_ = sumo::generate_network(options_, dir_.path);
    const std::string binary = options_.sumo_binary.empty() ? APSOLVE_SUMO_BINARY
                                                            : options_.sumo_binary;
    server_ = std::make_unique<SumoServer>(binary, sumo_args(0, false), dir_.path + "/sumo.log");
    try {
      const auto session = server_->session();
      const auto layouts = sumo::read_junctions(options_.grid_length, options_.scenario);
      for (std::uint32_t k = 0; k < 4; ++k) {
        junctions_[k].layout = layouts[k];
        for (std::size_t i = 0; i < layouts[k].lanes.size(); ++i)
          incoming_[layouts[k].lanes[i]] = {k, layouts[k].edges[i]};
      }
      routes_ = rl ? sumo::write_sumo_rl_routes(options_.arrival_probability, dir_.path)
                   : sumo::write_routes(sumo::read_demand(options_.grid_length),
                                        options_.arrival_probability, dir_.path);
    } catch (const std::exception& e) {
      server_->fail(fmt::format("reading the network {}", net_), e);
    }
  }

  // The scenario is in the name, so that a saved policy says which one it was trained on.
  std::string name() const override {
    return is_sumo_rl(options_) ? "SUMO-2x2-sumo-rl" : "SUMO-2x2";
  }
  std::uint32_t observation_size() const override { return 4 * kJunctionObservation; }
  const ActionSpace& action_space() const override { return space_; }
  std::uint32_t max_episode_steps() const override { return options_.episode_steps; }
  void seed(std::uint64_t seed) override { rng_.seed(seed); }

  void reset(std::span<float> observation) override {
    check_size(observation.size(), observation_size(), "observation");
    // Each episode draws SUMO's seed (31 bits, SUMO takes an int) from the task's generator.
    const auto sumo_seed = static_cast<std::uint32_t>(rng_() >> 33);
    try {
      const auto session = server_->session();
      libtraci::Simulation::load(sumo_args(sumo_seed, true));
      // The warm-up runs the network's own program (sumo_rl: the authors' 32 s / 2 s cycle).
      if (warmup_ > 0) libtraci::Simulation::step(static_cast<double>(warmup_));
      for (auto& j : junctions_) {
        for (const auto& lane : j.layout.lanes)
          libtraci::Lane::subscribe(lane, {libsumo::LAST_STEP_VEHICLE_NUMBER,
                                           libsumo::LAST_STEP_VEHICLE_HALTING_NUMBER,
                                           libsumo::VAR_WAITING_TIME});
        if (is_sumo_rl(options_)) {
          const auto& id = j.layout.id;
          // The program's green (or the yellow after it) goes on: SUMO-RL's phase // 2.
          j.setting = static_cast<std::uint32_t>(libtraci::TrafficLight::getPhase(id)) / 2;
          j.shown = libtraci::TrafficLight::getRedYellowGreenState(id);
        } else {
          j.setting = options_.initial_setting;
          j.shown = j.layout.states[j.setting];
        }
        j.elapsed = 0;
        j.yellow_left = 0;
        libtraci::TrafficLight::setRedYellowGreenState(j.layout.id, j.shown);
      }
      libtraci::Simulation::subscribe(std::vector<int>{libsumo::VAR_DEPARTED_VEHICLES_IDS});
      time_ = warmup_;
      waiting_book_.clear();
      departures_.clear();
      read_lanes(false);
    } catch (const std::exception& e) {
      server_->fail("reset", e);
    }
    observe(observation);
    in_episode_ = true;
  }

  StepResult step(std::span<const float> action, std::span<float> observation) override {
    if (!in_episode_) throw std::logic_error("SUMO-2x2: step without reset");
    check_size(action.size(), space_.width(), "action");
    check_size(observation.size(), observation_size(), "observation");
    for (std::size_t i = 0; i < action.size(); ++i)
      if (!std::isfinite(action[i]))
        throw std::invalid_argument(fmt::format("SUMO-2x2: action {} is not finite", i));
    try {
      const auto session = server_->session();
      for (std::uint32_t k = 0; k < 4; ++k) {
        Junction& j = junctions_[k];
        const auto slice = action.subspan(space_.offset(k), kSettings);
        const auto s = static_cast<std::uint32_t>(
            std::max_element(slice.begin(), slice.end()) - slice.begin());
        // A change before the minimum green is refused: the setting is kept and ages.
        if (s != j.setting && j.elapsed >= min_green_[k]) {
          j.setting = s;
          j.elapsed = 0;
        }
      }
      time_ += options_.decision_seconds;
      // sumo_rl: every vehicle (3 L around the top-left junction covers the network) with its
      // lane and accumulated waiting time, for SUMO-RL's waiting time, at the decision's end
      // only: results for every second would double the step's time.
      if (is_sumo_rl(options_))
        libtraci::Junction::subscribeContext(
            junctions_[0].layout.id, libsumo::CMD_GET_VEHICLE_VARIABLE,
            3.0 * options_.grid_length,
            {libsumo::VAR_LANE_ID, libsumo::VAR_ACCUMULATED_WAITING_TIME}, double(time_),
            double(time_));
      // One decision holds for decision_seconds simulated seconds; the yellow runs per second.
      for (std::uint32_t second = 0; second < options_.decision_seconds; ++second) {
        for (auto& j : junctions_) {
          std::string next = next_signal(j.shown, j.layout.states[j.setting], j.yellow_left,
                                         options_.yellow_seconds);
          if (next != j.shown) {
            j.shown = std::move(next);
            libtraci::TrafficLight::setRedYellowGreenState(j.layout.id, j.shown);
          }
        }
        libtraci::Simulation::step();
        count_departures();
        for (auto& j : junctions_) {
          ++j.elapsed;
          if (j.yellow_left > 0) --j.yellow_left;
        }
      }
      read_lanes(true);
    } catch (const std::exception& e) {
      server_->fail("step", e);
    }
    // 1 / W with W the junction's waiting time at the decision; no one waiting is the best, 1.
    StepResult result;
    result.reward = 1.0;
    for (const auto& j : junctions_) {
      const double r = j.waiting > 0.0 ? std::min(1.0, 1.0 / j.waiting) : 1.0;
      result.reward = std::min(result.reward, r);
    }
    observe(observation);
    return result;
  }

  double simulation_time() const override {
    return query([] { return libtraci::Simulation::getTime(); });
  }
  std::uint32_t vehicles_in_network() const override {
    return static_cast<std::uint32_t>(query([] { return libtraci::Vehicle::getIDCount(); }));
  }
  const std::string& junction_id(std::uint32_t k) const override {
    return junctions_.at(k).layout.id;
  }
  std::uint32_t light_setting(std::uint32_t k) const override { return junctions_.at(k).setting; }
  const std::string& signal_state(std::uint32_t k) const override { return junctions_.at(k).shown; }
  std::string signal_in_sumo(std::uint32_t k) const override {
    const auto& id = junctions_.at(k).layout.id;
    return query([&] { return libtraci::TrafficLight::getRedYellowGreenState(id); });
  }
  double junction_waiting_time(std::uint32_t k) const override { return junctions_.at(k).waiting; }
  std::uint32_t light_elapsed(std::uint32_t k) const override { return junctions_.at(k).elapsed; }
  const std::map<std::string, std::uint64_t>& departures() const override { return departures_; }
  SumoScenario scenario() const override { return options_.scenario; }
  const std::string& work_dir() const override { return dir_.path; }
  int sumo_pid() const override { return static_cast<int>(server_->pid()); }

private:
  std::vector<std::string> sumo_args(std::uint32_t seed, bool with_routes) const {
    std::vector<std::string> a{"--net-file", net_};
    if (with_routes) a.insert(a.end(), {"--route-files", routes_});
    // sumo_rl: the authors' max_depart_delay = 0 (a vehicle that cannot enter at once is
    // dropped) and SUMO-RL's --waiting-time-memory 10000 (accumulated waiting times).
    if (is_sumo_rl(options_))
      a.insert(a.end(), {"--max-depart-delay", "0", "--waiting-time-memory", "10000"});
    a.insert(a.end(),
             {"--seed", std::to_string(seed), "--step-length", "1", "--begin", "0",
              "--time-to-teleport", fmt::format("{}", options_.time_to_teleport),
              // quiet: no progress, warnings or reports; no schema look-ups (no SUMO_HOME)
              "--no-step-log", "true", "--no-warnings", "true", "--duration-log.disable", "true",
              "--xml-validation", "never", "--xml-validation.net", "never",
              "--xml-validation.routes", "never"});
    return a;
  }

  template <class F>
  auto query(F f) const -> decltype(f()) {
    try {
      const auto session = server_->session();
      return f();
    } catch (const std::exception& e) {
      server_->fail("query", e);
    }
  }

  static void check_size(std::size_t got, std::size_t want, const char* what) {
    if (got != want)
      throw std::invalid_argument(fmt::format("SUMO-2x2: {} of {}, expected {}", what, got, want));
  }

  // Vehicles inserted in the last second, per flow (a flow's vehicle is "<flow>.<n>").
  void count_departures() {
    const auto r = libtraci::Simulation::getSubscriptionResults();
    const auto it = r.find(libsumo::VAR_DEPARTED_VEHICLES_IDS);
    if (it == r.end()) return;
    if (const auto* ids = dynamic_cast<const libsumo::TraCIStringList*>(it->second.get()))
      for (const auto& v : ids->value) ++departures_[v.substr(0, v.rfind('.'))];
  }

  // sumo_rl: SUMO-RL's waiting time of each junction, from the context subscriptions.
  void book_waiting() {
    for (auto& j : junctions_) j.waiting = 0.0;
    for (const auto& [vehicle, vars] :
         libtraci::Junction::getContextSubscriptionResults(junctions_[0].layout.id)) {
      const auto lane_it = vars.find(libsumo::VAR_LANE_ID);
      const auto wait_it = vars.find(libsumo::VAR_ACCUMULATED_WAITING_TIME);
      const auto* wait = wait_it == vars.end()
                             ? nullptr
                             : dynamic_cast<const libsumo::TraCIDouble*>(wait_it->second.get());
      if (lane_it == vars.end() || wait == nullptr)
        throw std::runtime_error(fmt::format("no lane or waiting time for {}", vehicle));
      const auto at = incoming_.find(lane_it->second->getString());
      if (at == incoming_.end()) continue;  // inside a junction or leaving the grid
      junctions_[at->second.first].waiting +=
          waiting_book_.add(vehicle, at->second.second, wait->value);
    }
  }

  // The lanes' values and each junction's waiting time; sumo_rl books it at decisions only,
  // as SUMO-RL computes it for the reward only.
  void read_lanes(bool decision) {
    const auto all = libtraci::Lane::getAllSubscriptionResults();
    const auto value = [&](const std::string& lane, int var) {
      const libsumo::TraCIResult* v = nullptr;
      if (const auto it = all.find(lane); it != all.end())
        if (const auto jt = it->second.find(var); jt != it->second.end()) v = jt->second.get();
      if (const auto* i = dynamic_cast<const libsumo::TraCIInt*>(v)) return double(i->value);
      if (const auto* d = dynamic_cast<const libsumo::TraCIDouble*>(v)) return d->value;
      throw std::runtime_error(fmt::format("no value {:#x} for lane {}", var, lane));
    };
    for (auto& j : junctions_) {
      const auto n = j.layout.lanes.size();
      j.vehicles.assign(n, 0.0);
      j.halting.assign(n, 0.0);
      j.waiting = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        const std::string& lane = j.layout.lanes[i];
        j.vehicles[i] = value(lane, libsumo::LAST_STEP_VEHICLE_NUMBER);
        j.halting[i] = value(lane, libsumo::LAST_STEP_VEHICLE_HALTING_NUMBER);
        j.waiting += value(lane, libsumo::VAR_WAITING_TIME);
      }
    }
    if (is_sumo_rl(options_)) {
      if (decision) book_waiting();
      else
        for (auto& j : junctions_) j.waiting = 0.0;
    }
  }

  // Per junction: one-hot setting (4), elapsed time (1), vehicle and halting densities per
  // incoming lane (8 + 8, zero past the junction's lanes).
  void observe(std::span<float> o) const {
    std::fill(o.begin(), o.end(), 0.0f);
    for (std::uint32_t k = 0; k < 4; ++k) {
      const Junction& j = junctions_[k];
      float* p = o.data() + k * kJunctionObservation;
      p[j.setting] = 1.0f;
      p[kSettings] = static_cast<float>(std::min(1.0, j.elapsed / elapsed_normaliser_));
      for (std::size_t i = 0; i < j.layout.lanes.size(); ++i) {
        const double cap = j.layout.capacity[i];
        p[kSettings + 1 + i] = static_cast<float>(std::min(1.0, j.vehicles[i] / cap));
        p[kSettings + 1 + kLanesObserved + i] =
            static_cast<float>(std::min(1.0, j.halting[i] / cap));
      }
    }
  }

  SumoTaskOptions options_;
  ActionSpace space_;
  WorkDir dir_;  // declared before server_: outlives the SUMO process that reads it
  std::string net_, routes_;
  std::unique_ptr<SumoServer> server_;
  std::array<Junction, 4> junctions_;
  std::array<std::uint32_t, 4> min_green_{};
  double elapsed_normaliser_ = 60.0;
  std::uint32_t warmup_ = 0;
  std::uint64_t time_ = 0;  // simulated seconds at the end of the last step
  WaitingBook waiting_book_;
  // Incoming lane -> (its junction, its edge).
  std::unordered_map<std::string, std::pair<std::uint32_t, std::string>> incoming_;
  std::map<std::string, std::uint64_t> departures_;
  std::mt19937_64 rng_{0};
  bool in_episode_ = false;
};

}  // namespace

std::unique_ptr<Env> make_sumo_task(const SumoTaskOptions& options) {
  return std::make_unique<SumoGridTask>(options);
}

}  // namespace apsolve::apac
