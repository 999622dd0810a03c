// A trained actor that outlives its run: apac-train writes the final one (and, on request,
// each evaluation's) beside the run's CSV, and `apac-train --evaluate POLICY` replays it.
// The file is a torch archive: format "apac-policy/1", the algorithm, the actor's widths and
// standard-deviation parameterisation, the task's observation size, action width and
// persistence vector (checked against the task it is replayed on), where it came from (task
// name, run seed, evaluation index, step) and the actor's weights.
#pragma once
#include <cstdint>
#include <memory>
#include <string>

#include "apsolve/apac/agent.hpp"

namespace apsolve::apac {

struct PolicyInfo {
  std::string task;                  // the environment's name()
  std::uint64_t seed = 0;            // of the run
  std::uint64_t evaluation = 0;      // index of the evaluation that scored this actor
  std::uint64_t step = 0;            // environment steps of training behind it
};

// Writes atomically (PATH.tmp, then rename); throws c10::Error on an I/O failure.
void save_policy(const std::string& path, const Agent& agent, std::uint32_t observation_size,
                 const PolicyInfo& info);

struct LoadedPolicy {
  std::shared_ptr<Agent> agent;  // its actor restored; critics untrained
  PolicyInfo info;
};
// Throws std::invalid_argument naming the file for an unreadable file, another format, or a
// task whose observation size, action width or persistence differs from the policy's.
LoadedPolicy load_policy(const std::string& path, const ActionSpace& space,
                         std::uint32_t observation_size);

}  // namespace apsolve::apac
