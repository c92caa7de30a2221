// SB3's RolloutBuffer: n_steps transitions of n_envs environments, then GAE(lambda)
// advantages and returns (compute_returns_and_advantage). Rows are stored step-major,
// flat index = t * n_envs + e; the order only matters to minibatch sampling.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "rl/policy.h"

namespace gwrl::rl {

class RolloutBuffer {
 public:
  RolloutBuffer(int n_steps, int n_envs, int obs_dim, int action_dim);

  int n_steps() const { return n_steps_; }
  int n_envs() const { return n_envs_; }
  int obs_dim() const { return obs_dim_; }
  int action_dim() const { return action_dim_; }
  int size() const { return n_steps_ * n_envs_; }
  int pos() const { return pos_; }
  bool full() const { return pos_ == n_steps_; }
  void reset() { pos_ = 0; }

  // Slots of the current step for all envs, to be filled in place, then commit().
  float* obs_slot() { return &obs_[row(pos_)]; }  // [n_envs, obs_dim]
  float* action_slot() { return &actions_[static_cast<size_t>(pos_) * n_envs_ * action_dim_]; }
  float* reward_slot() { return &rewards_[static_cast<size_t>(pos_) * n_envs_]; }
  float* value_slot() { return &values_[static_cast<size_t>(pos_) * n_envs_]; }
  float* log_prob_slot() { return &log_probs_[static_cast<size_t>(pos_) * n_envs_]; }
  uint8_t* episode_start_slot() { return &episode_starts_[static_cast<size_t>(pos_) * n_envs_]; }
  void commit();  // advances pos; throws when full

  // GAE over the filled buffer. last_values [n_envs]: V(obs after the last step);
  // dones [n_envs]: whether that last step ended the episode (terminated or truncated;
  // truncation was already folded into the reward as + gamma * V(terminal obs)).
  void compute_returns_and_advantage(const float* last_values, const uint8_t* dones, float gamma,
                                     float gae_lambda);

  // Flat views, [size()] or [size(), dim].
  const float* obs() const { return obs_.data(); }
  const float* actions() const { return actions_.data(); }
  const float* rewards() const { return rewards_.data(); }
  const float* values() const { return values_.data(); }
  const float* log_probs() const { return log_probs_.data(); }
  const uint8_t* episode_starts() const { return episode_starts_.data(); }
  const float* advantages() const { return advantages_.data(); }
  const float* returns() const { return returns_.data(); }

 private:
  size_t row(int t) const { return static_cast<size_t>(t) * n_envs_ * obs_dim_; }

  int n_steps_, n_envs_, obs_dim_, action_dim_, pos_ = 0;
  AlignedFloats obs_, actions_, rewards_, values_, log_probs_, advantages_, returns_;
  std::vector<uint8_t> episode_starts_;
};

// The GAE recursion on raw arrays laid out [n_steps, n_envs] (what the buffer calls):
// delta_t = r_t + gamma * V_{t+1} * (1 - start_{t+1}) - V_t, A_t = delta_t + gamma * lambda
// * (1 - start_{t+1}) * A_{t+1}, with V_T = last_values and start_T = dones; R = A + V.
void compute_gae(int n_steps, int n_envs, const float* rewards, const float* values,
                 const uint8_t* episode_starts, const float* last_values, const uint8_t* dones,
                 float gamma, float gae_lambda, float* advantages, float* returns);

// 1 - Var[y_true - y_pred] / Var[y_true] (SB3 explained_variance; NaN when Var[y_true] = 0).
double explained_variance(const float* y_pred, const float* y_true, int n);

}  // namespace gwrl::rl
