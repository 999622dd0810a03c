// The trainer's checkpoint (TrainOptions::checkpoint): one torch archive holding the agent,
// the replay buffer, both random generators and the loop's counters, written atomically.
#pragma once
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "apsolve/apac/train.hpp"

namespace apsolve::apac::detail {

// Sums over the gradient steps since the last evaluation.
struct IntervalStats {
  double critic_loss = 0.0, actor_loss = 0.0, alpha = 0.0, log_prob = 0.0;
  std::uint64_t updates = 0;
  void add(const UpdateStats& s);
  void fill(EvaluationRecord& e) const;  // the means; a zero count leaves zeros
};

// Where the loop stands at an episode boundary.
struct LoopState {
  std::uint64_t step = 0, episodes = 0;
  double last_return = 0.0, seconds = 0.0;
  IntervalStats interval;
  std::vector<EvaluationRecord> evaluations;
};

// `key` names the run (algorithm, seed, variants, buffer shape); load refuses a checkpoint
// with another key (std::invalid_argument naming the file) and throws std::runtime_error for
// an unreadable one. A null buffer is left out (TrainOptions::checkpoint_buffer); loading such
// a checkpoint leaves the buffer as it is.
void save_checkpoint(const std::string& path, const std::string& key, const Agent& agent,
                     const ReplayBuffer* buffer, const LoopState& state,
                     const std::mt19937_64& rng);
void load_checkpoint(const std::string& path, const std::string& key, Agent& agent,
                     ReplayBuffer& buffer, LoopState& state, std::mt19937_64& rng);

}  // namespace apsolve::apac::detail
