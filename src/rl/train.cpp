// train_policy: OnPolicyTrainer + checkpoints + resume + progress bar.
#include "rl/train.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "util/progress.h"

namespace gwrl::rl {
namespace {

PolicyCheckpoint snapshot(const OnPolicyTrainer& t, const envs::Env& env,
                          const ObservationEncoder& enc, int64_t total_steps, bool with_state) {
  PolicyCheckpoint c;
  c.env = env.name();
  c.repr = enc.spec().name;
  c.models = enc.model_paths();
  c.config = t.config();
  c.seed = t.seed();
  c.num_timesteps = t.num_timesteps();
  c.total_steps = total_steps;
  c.policy = std::make_shared<ActorCriticPolicy>(t.policy());
  if (with_state) c.trainer = t.save_state();
  return c;
}

void check_same_run(const PolicyCheckpoint& c, const envs::Env& env, const ObservationEncoder& enc,
                    const AlgoConfig& config, uint64_t seed, const std::string& path) {
  auto bad = [&](const std::string& what) {
    throw std::invalid_argument("cannot resume from " + path + ": " + what);
  };
  if (!c.trainer) bad("it holds no trainer state");
  if (c.env != env.name()) bad("trained on env '" + c.env + "', not '" + env.name() + "'");
  if (c.repr != enc.spec().name)
    bad("trained on observation '" + c.repr + "', not '" + enc.spec().name + "'");
  if (c.seed != seed) bad("seed " + std::to_string(c.seed) + ", not " + std::to_string(seed));
  if (algo_config_to_json(c.config) != algo_config_to_json(config))
    bad("its algorithm config differs: " + algo_config_to_json(c.config).dump());
}

}  // namespace

TrainResult train_policy(const envs::Env& prototype, ObservationEncoder& encoder,
                         const AlgoConfig& config, const TrainOptions& options) {
  config.validate();
  if (options.total_steps < 1)
    throw std::invalid_argument("train_policy: total_steps must be >= 1");
  if (options.checkpoint_every < 0)
    throw std::invalid_argument("train_policy: checkpoint_every must be >= 0");
  OnPolicyTrainer trainer(prototype, encoder, config, options.seed, options.threads);
  TrainResult result;
  const std::string& path = options.checkpoint_path;
  if (options.resume && !path.empty() && std::filesystem::exists(path)) {
    PolicyCheckpoint c = load_policy_checkpoint(path);
    check_same_run(c, prototype, encoder, config, options.seed, path);
    trainer.policy().params() = c.policy->params();
    trainer.load_state(*c.trainer);
    result.resumed = true;
  }
  ProgressBar bar("train " + algo_name(config.algo) + " " + encoder.spec().name,
                  options.total_steps, options.progress);
  const int64_t start_steps = trainer.num_timesteps();
  int64_t next_checkpoint =
      options.checkpoint_every > 0
          ? (start_steps / options.checkpoint_every + 1) * options.checkpoint_every
          : INT64_MAX;
  const auto start = std::chrono::steady_clock::now();
  // A cancel is honoured between iterations, the only points a resume can start from (a
  // rollout's environments move on before its update), with a checkpoint there: a stage
  // stopped before its time limit (or interrupted) loses no finished iteration.
  std::atomic<bool> stop{false};
  auto after = [&](const OnPolicyTrainer& t) {
    char status[96];
    std::snprintf(status, sizeof status, "ep_rew_mean %.1f", t.mean_episode_return());
    bar.update(std::min(t.num_timesteps(), options.total_steps), status);
    const bool cancelled = options.cancel && options.cancel->load();
    if (!path.empty() && (t.num_timesteps() >= next_checkpoint || cancelled) &&
        t.num_timesteps() < options.total_steps) {
      save_policy_checkpoint(path, snapshot(t, prototype, encoder, options.total_steps, true));
      while (next_checkpoint <= t.num_timesteps()) next_checkpoint += options.checkpoint_every;
    }
    if (cancelled) stop = true;
  };
  result.completed = trainer.learn(options.total_steps, options.metrics, after, &stop);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.steps_per_second =
      static_cast<double>(trainer.num_timesteps() - start_steps) / std::max(result.seconds, 1e-9);
  result.ep_rew_mean = trainer.mean_episode_return();
  // Cancelled: the checkpoint of the last iteration is on disk already.
  result.checkpoint = snapshot(trainer, prototype, encoder, options.total_steps, result.completed);
  if (!path.empty() && result.completed) save_policy_checkpoint(path, result.checkpoint);
  bar.finish(result.completed ? "done" : "cancelled");
  return result;
}

}  // namespace gwrl::rl
