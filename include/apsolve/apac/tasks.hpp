// The task names apac-train accepts: the MuJoCo tasks (hopper, walker2d, halfcheetah, ant),
// sumo-2x2 when SUMO is installed,
// and any fa-mdp/1 model file (a path ending in .json, .cbor or .msgpack, optionally written
// tabular:PATH), run through TabularEnv.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "apsolve/apac/train.hpp"

namespace apsolve::apac {

// Options of one task family; unset keeps the task's default. Given for a task they do not
// apply to, task_factory refuses them.
struct TaskSettings {
  std::optional<std::uint32_t> decision_seconds;  // sumo-2x2: simulated seconds per decision
  std::optional<std::uint32_t> yellow_seconds;    // sumo-2x2: yellow before a red
  std::optional<std::string> sumo_scenario;       // sumo-2x2: "paper" or "sumo-rl"
};

// Builds a factory for the task, loading a model file once. Throws apsolve::InputError for a
// bad model file and std::invalid_argument for an unknown name or a setting it does not take.
EnvFactory task_factory(const std::string& task, const TaskSettings& settings = {});
std::vector<std::string> builtin_task_names();

// The task with its persistence vector replaced (App. F.2's varying-c study): one entry per
// action factor, each >= 1. Throws std::invalid_argument for the wrong count or a 0.
EnvFactory with_persistence(EnvFactory make_env, std::vector<std::uint32_t> persistence);

}  // namespace apsolve::apac
