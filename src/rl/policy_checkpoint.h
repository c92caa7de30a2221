// Policy checkpoints: the actor-critic parameters with what they were trained on (env,
// observation representation, model files, algorithm config, seed, steps) and, when
// written by a training run, the optimiser and trainer state needed to resume exactly.
// Stored with nn's versioned, checksummed, atomic checkpoint format.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "rl/observation.h"
#include "rl/on_policy.h"
#include "rl/policy.h"
#include "rl/rl_config.h"

namespace gwrl::rl {

struct PolicyCheckpoint {
  std::string env;    // environment name
  std::string repr;   // the observation representation it was trained on
  ModelPaths models;  // the encoder's model files
  AlgoConfig config;
  uint64_t seed = 0;
  int64_t num_timesteps = 0;  // environment steps trained
  int64_t total_steps = 0;    // the run's target
  std::shared_ptr<ActorCriticPolicy> policy;
  std::optional<TrainerState> trainer;  // present in checkpoints written while training
};

void save_policy_checkpoint(const std::string& path, const PolicyCheckpoint& ckpt);
// Throws std::runtime_error naming the file and what is wrong.
PolicyCheckpoint load_policy_checkpoint(const std::string& path);

}  // namespace gwrl::rl
