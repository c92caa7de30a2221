// N copies of an environment stepped together, with automatic reset (Stable-Baselines3's
// VecEnv semantics): when an episode ends, the returned observation is the first of the
// next episode and the last one is kept in terminal_obs, so PPO can bootstrap truncations.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "envs/env.h"

namespace gwrl::envs {

struct VecStepResult {
  std::vector<Observation> obs;   // [n] the observation to act on next
  std::vector<float> rewards;     // [n]
  std::vector<uint8_t> terminated, truncated;  // [n]
  // [n] where an episode ended this step: its last observation (before the automatic
  // reset), with the image if rendering is on; empty elsewhere.
  std::vector<Observation> terminal_obs;
  std::vector<double> episode_returns;  // [n] the finished episode's return, 0 elsewhere
  std::vector<int> episode_lengths;     // [n] the finished episode's length, 0 elsewhere

  bool done(int i) const { return terminated[size_t(i)] || truncated[size_t(i)]; }
};

class VecEnv {
 public:
  // Copies `prototype` n times. Episode k of copy i starts from seed
  // mix_seed(mix_seed(seed, i), k), so runs are reproducible whatever the stepping order.
  VecEnv(const Env& prototype, int n, uint64_t seed);

  int size() const { return int(envs_.size()); }
  Env& env(int i) { return *envs_.at(size_t(i)); }
  const Env& env(int i) const { return *envs_.at(size_t(i)); }
  // Floats per copy in the action array: 1 for discrete spaces, the box dimension otherwise.
  int action_width() const;
  void set_render(bool render);

  // Starts every copy's first episode; returns the n first observations.
  std::vector<Observation> reset();
  // actions: [n, action_width()], row-major.
  VecStepResult step(std::span<const float> actions);

  int64_t episodes_finished() const { return episodes_finished_; }

 private:
  Observation start_episode(int i);

  uint64_t seed_;
  std::vector<std::unique_ptr<Env>> envs_;
  std::vector<int64_t> episode_index_;  // [n] episodes started per copy
  std::vector<double> running_return_;  // [n]
  std::vector<int> running_length_;     // [n]
  int64_t episodes_finished_ = 0;
  bool started_ = false;
};

}  // namespace gwrl::envs
