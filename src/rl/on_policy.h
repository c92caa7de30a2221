// SB3's OnPolicyAlgorithm loop (collect_rollouts + train) for PPO and A2C over n_envs
// copies of an environment: auto-reset, truncation bootstrapping with the terminal
// observation, GAE, SB3-named metrics. Every random draw derives from (seed, iteration),
// and each environment's episode is remembered as (reset seed, actions so far), so a
// checkpoint taken between iterations resumes bit-identically.
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <vector>

#include "envs/env.h"
#include "rl/flat_optimizer.h"
#include "rl/losses.h"
#include "rl/observation.h"
#include "rl/policy.h"
#include "rl/rl_config.h"
#include "rl/rollout_buffer.h"
#include "util/metrics.h"

namespace gwrl::rl {

// One environment copy with the episode it is in.
struct EnvSlot {
  std::unique_ptr<envs::Env> env;
  envs::Observation obs;               // the current observation
  uint64_t episodes_started = 0;       // resets so far (the next reset's seed index)
  uint64_t episode_seed = 0;           // the current episode's reset seed
  std::vector<float> episode_actions;  // actions taken in it (for replay on resume)
  double episode_return = 0;
  int episode_length = 0;
  bool episode_start = true;  // SB3 _last_episode_starts
};

struct EpisodeInfo {
  double ret;
  int length;
};

// Everything besides the policy parameters that a resumed run needs.
struct TrainerState {
  int64_t num_timesteps = 0, iteration = 0, n_updates = 0;
  std::vector<float> opt_m, opt_v;
  int64_t opt_steps = 0;
  struct Slot {
    uint64_t episodes_started, episode_seed;
    std::vector<float> actions;
    double episode_return;
    int episode_length;
    bool episode_start;
  };
  std::vector<Slot> slots;
  std::vector<EpisodeInfo> episode_window;
};

class OnPolicyTrainer {
 public:
  // The policy is created and initialised from `seed`; threads only changes speed.
  OnPolicyTrainer(const envs::Env& prototype, ObservationEncoder& encoder, const AlgoConfig& config,
                  uint64_t seed, int threads = 1);

  // Runs iterations until num_timesteps >= total_steps (SB3 learn: the last rollout is
  // completed, so the count rounds up to n_steps * n_envs). `after_iteration` is called
  // after each update; returns false if cancelled (the partial rollout is dropped).
  bool learn(int64_t total_steps, const MetricsSink& metrics,
             const std::function<void(const OnPolicyTrainer&)>& after_iteration = {},
             const std::atomic<bool>* cancel = nullptr);

  // One SB3 collect_rollouts into rollout_buffer() (public for tests and benchmarks);
  // false if cancelled.
  bool collect_rollout(const std::atomic<bool>* cancel = nullptr);
  const RolloutBuffer& rollout_buffer() const { return buffer_; }
  const ObservationEncoder& encoder() const { return encoder_; }

  int64_t num_timesteps() const { return state_.num_timesteps; }
  int64_t iteration() const { return state_.iteration; }
  const ActorCriticPolicy& policy() const { return *policy_; }
  ActorCriticPolicy& policy() { return *policy_; }
  const AlgoConfig& config() const { return config_; }
  uint64_t seed() const { return seed_; }
  // Means over the last stats_window episodes (NaN before the first episode ends).
  double mean_episode_return() const;
  double mean_episode_length() const;

  TrainerState save_state() const;
  // Restores a state saved by a trainer built with the same arguments: replays each
  // environment's current episode from its seed and actions.
  void load_state(const TrainerState& state);

 private:
  void reset_slot(EnvSlot& slot);
  void encode_slots();
  void train(int64_t total_steps, const MetricsSink& metrics);
  LossTerms update_minibatch(const std::vector<int64_t>& indices, size_t begin, size_t end,
                             bool* skip_for_kl, double target_kl);
  double current_lr(int64_t total_steps) const;
  void log_rollout(const MetricsSink& metrics, double fps) const;

  AlgoConfig config_;
  uint64_t seed_;
  int threads_;
  ObservationEncoder& encoder_;
  std::unique_ptr<ActorCriticPolicy> policy_;
  std::unique_ptr<FlatOptimizer> optimizer_;
  RolloutBuffer buffer_;
  std::vector<EnvSlot> slots_;
  AlignedFloats features_;  // [n_envs, obs_dim]: the encoded current observations
  PolicyWorkspace rollout_ws_;
  std::vector<PolicyWorkspace> chunk_ws_;
  std::vector<AlignedFloats> chunk_grads_;
  AlignedFloats grads_;
  // Minibatch scratch, gathered contiguous.
  AlignedFloats mb_obs_, mb_actions_, mb_old_logp_, mb_adv_, mb_returns_;
  AlignedFloats d_logp_, d_entropy_, d_value_;
  std::deque<EpisodeInfo> window_;
  double current_lr_ = 0;
  TrainerState state_;
};

// Seeds: the reset seed of an environment slot's k-th episode during training.
uint64_t training_episode_seed(uint64_t seed, int slot, uint64_t episode);

}  // namespace gwrl::rl
