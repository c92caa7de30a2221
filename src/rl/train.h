// The policy-training entry point the CLI, the experiment pipeline and the server call:
// builds the SB3-style trainer, runs it with periodic checkpoints (and one where a cancel
// stops it), resumes from one.
//
//   auto env = envs::make_env("simple-shapes");
//   auto enc = make_observation_encoder("attr", *env, {});
//   TrainOptions o; o.seed = 0; o.total_steps = 200000; o.checkpoint_path = "p.ckpt";
//   TrainResult r = train_policy(*env, *enc, authors_ppo(), o);
//   EvalResult e = evaluate_policy(*r.checkpoint.policy, *env, *enc, EvalOptions{});
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "envs/env.h"
#include "rl/observation.h"
#include "rl/policy_checkpoint.h"
#include "rl/rl_config.h"
#include "util/metrics.h"

namespace gwrl::rl {

struct TrainOptions {
  uint64_t seed = 0;
  int64_t total_steps = 200000;  // environment steps (rounded up to whole rollouts)
  // Minibatch gradient threads (two row chunks); results do not depend on it. On a busy
  // 2-core machine the per-minibatch synchronisation costs more than it saves: keep 1.
  // Observation encoders use nn::set_num_threads.
  int threads = 1;
  MetricsSink metrics;           // SB3-named metrics (rollout/ep_rew_mean, train/approx_kl...)
  std::string checkpoint_path;   // empty: none written
  int64_t checkpoint_every = 0;  // steps between checkpoints; 0: only at the end
  bool resume = false;           // continue from checkpoint_path when it exists
  bool progress = false;         // terminal progress bar
  // Set to stop: at the end of the current iteration (rollout and update), checkpointed
  // there when checkpoint_path is set.
  const std::atomic<bool>* cancel = nullptr;
};

struct TrainResult {
  // The final policy (with trainer state; written to checkpoint_path). When cancelled: the
  // policy of the last completed iteration, without trainer state (the checkpoint of that
  // iteration, written when cancelled, is the resume point).
  PolicyCheckpoint checkpoint;
  bool completed = false;  // false when cancelled
  bool resumed = false;
  double seconds = 0;
  double steps_per_second = 0;  // environment steps of this call / wall time
  double ep_rew_mean = 0;       // over the last stats_window training episodes (NaN if none)
};

// Throws std::invalid_argument for a bad config or a checkpoint of another run.
TrainResult train_policy(const envs::Env& prototype, ObservationEncoder& encoder,
                         const AlgoConfig& config, const TrainOptions& options);

}  // namespace gwrl::rl
