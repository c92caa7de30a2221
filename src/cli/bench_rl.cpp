// `gwrl bench rl`: PPO end-to-end environment steps per second (rollouts + updates, the
// authors' settings) on Simple Shapes with each requested observation, plus rollout-only
// throughput. Model-based observations use the given checkpoints or, when none are
// given, freshly initialised models of the default size (speed does not depend on weights).
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/command.h"
#include "envs/env.h"
#include "nn/threads.h"
#include "rl/observation.h"
#include "rl/on_policy.h"
#include "util/args.h"

namespace gwrl::cli {
namespace {

struct Figures {
  double end_to_end = 0, rollout = 0;
  int64_t steps = 0;
};

Figures measure(const envs::Env& env, rl::ObservationEncoder& enc, const rl::AlgoConfig& cfg,
                int64_t steps, int threads) {
  using clock = std::chrono::steady_clock;
  Figures f;
  {
    rl::OnPolicyTrainer t(env, enc, cfg, 0, threads);
    const auto start = clock::now();
    t.learn(steps, {});
    f.steps = t.num_timesteps();
    f.end_to_end =
        static_cast<double>(f.steps) / std::chrono::duration<double>(clock::now() - start).count();
  }
  {
    rl::OnPolicyTrainer t(env, enc, cfg, 1, threads);
    const int64_t per = static_cast<int64_t>(cfg.n_steps) * cfg.n_envs;
    const int64_t rollouts = std::max<int64_t>(1, steps / per / 4);
    const auto start = clock::now();
    for (int64_t i = 0; i < rollouts; ++i) t.collect_rollout();
    f.rollout = static_cast<double>(rollouts * per) /
                std::chrono::duration<double>(clock::now() - start).count();
  }
  return f;
}

int run_bench_rl(const std::vector<std::string>& args) {
  ArgParser p("gwrl bench rl", "PPO environment steps/s on Simple Shapes (authors' settings)");
  p.option("obs", "attr,gw_v", "observations to measure, comma-separated")
      .option("env", "simple-shapes", environment_help())
      .option("steps", "40960", "steps per end-to-end measurement (10 rollouts of 4096)")
      .option("image-steps", "8192", "steps for observations that need images")
      .option("threads", "2", "threads of the observation encoders (nn kernels)")
      .option("grad-threads", "1", "threads of the minibatch gradients")
      .option("n-envs", "1", "environment copies (n_steps is scaled to keep 4096 per rollout)")
      .option("vae", "", "image VAE checkpoint (default: a fresh one)")
      .option("model", "", "multimodal model checkpoint (default: a fresh one)")
      .flag("json", "print one JSON object");
  if (!p.parse(args)) return 0;
  const int threads = static_cast<int>(p.get_int("threads"));
  const int grad_threads = static_cast<int>(p.get_int("grad-threads"));
  nn::set_num_threads(threads);
  const int n_envs = static_cast<int>(p.get_int("n-envs"));
  if (n_envs < 1 || 4096 % n_envs != 0)
    throw UsageError("gwrl bench rl: --n-envs must divide 4096");
  rl::AlgoConfig cfg = rl::authors_ppo();
  cfg.n_envs = n_envs;
  cfg.n_steps = 4096 / n_envs;
  const auto env = envs::make_env(p.get("env"));
  nlohmann::json out{{"env", env->name()},
                     {"algo", "ppo (authors' settings)"},
                     {"threads", threads},
                     {"grad_threads", grad_threads},
                     {"n_envs", n_envs}};
  for (const std::string& repr : split_list(p.get("obs"))) {
    // Without model files, fresh models of the default size: speed does not depend on weights.
    auto enc = rl::make_observation_encoder(repr, *env, {p.get("vae"), p.get("model"), true});
    const int64_t steps = enc->needs_image() ? p.get_int("image-steps") : p.get_int("steps");
    const Figures f = measure(*env, *enc, cfg, steps, grad_threads);
    out[repr + "_steps_per_s"] = f.end_to_end;
    out[repr + "_rollout_steps_per_s"] = f.rollout;
    if (!p.get_flag("json"))
      std::printf(
          "%-12s PPO end-to-end %9.0f steps/s   rollout only %9.0f steps/s   (%lld steps)\n",
          repr.c_str(), f.end_to_end, f.rollout, static_cast<long long>(f.steps));
  }
  if (p.get_flag("json")) std::printf("%s\n", out.dump(2).c_str());
  return 0;
}

const CommandRegistrar kBenchRl{
    {"bench rl", "PPO environment steps/s on Simple Shapes (attr, gw_v observations)",
     run_bench_rl}};

}  // namespace
}  // namespace gwrl::cli
