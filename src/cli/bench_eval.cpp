// `gwrl bench eval`: evaluation steps/s of a policy under each failing-sensor condition of
// a preset's robustness block (rl/sensor.h; the conditions its robust stages evaluate), with
// images rendered only for the steps that read them and, for comparison, at every step (as
// a traced evaluation renders them). The policy is a fresh one with random weights; the
// models are the given checkpoints or fresh `cpu`-size ones.
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/command.h"
#include "envs/env.h"
#include "experiment/config.h"
#include "experiment/presets.h"
#include "experiment/stages.h"
#include "nn/threads.h"
#include "rl/evaluation.h"
#include "rl/observation.h"
#include "rl/rl_config.h"
#include "rl/sensor.h"
#include "util/args.h"

namespace gwrl::cli {
namespace {

// The conditions a robust stage of `preset`'s robustness block evaluates for one policy.
std::vector<rl::SensorCondition> conditions(const std::string& preset, bool multimodal) {
  const experiment::ExperimentConfig c =
      experiment::parse_config(experiment::preset_config(preset));
  if (!c.robustness.enabled())
    throw UsageError("gwrl bench eval: the preset '" + preset + "' has no robustness block");
  std::vector<rl::SensorCondition> out;
  for (const auto& rc : experiment::robustness_conditions(c.robustness, !multimodal))
    out.push_back({rl::parse_sensor_setting(rc.at("setting")), rc.at("level").get<double>()});
  return out;
}

struct Timed {
  rl::EvalResult result;
  double seconds = 0;
};

Timed timed_eval(const rl::ActorCriticPolicy& policy, const envs::Env& env, rl::SensorModel& m,
                 const rl::EvalOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  Timed t{rl::evaluate_policy(policy, env, m, o), 0};
  t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return t;
}

int run_bench_eval(const std::vector<std::string>& args) {
  ArgParser p("gwrl bench eval",
              "evaluation steps/s under failing sensors, images on demand and every step");
  p.option("env", "factory", environment_help())
      .option("repr", "gw", "the representation (attr, v, gw, gw_nocycle, clip, avae)")
      .option("train", "attr", "the policy's training modality (attr or v)")
      .option("episodes", "16", "episodes per condition")
      .option("preset", "standard", "the preset whose robustness block gives the conditions")
      .option("threads", "1", "threads of the observation encoders (a robust stage's share)")
      .option("vae", "", "image VAE checkpoint (default: a fresh one)")
      .option("model", "", "multimodal model checkpoint (default: a fresh one)")
      .flag("json", "print one JSON object");
  if (!p.parse(args)) return 0;
  nn::set_num_threads(int(p.get_int("threads")));
  const auto env = envs::make_env(p.get("env"));
  const std::string rep = p.get("repr"), train = p.get("train");
  if (train != "attr" && train != "v") throw UsageError("gwrl bench eval: --train attr or v");
  const bool multimodal = !experiment::is_unimodal(rep);
  const std::string other = train == "v" ? "attr" : "v";
  const rl::ModelPaths paths{p.get("vae"), p.get("model"), true};
  auto name = [&](const std::string& m) { return multimodal ? rep + "_" + m : m; };
  auto trained = rl::make_observation_encoder(multimodal ? name(train) : train, *env, paths);
  std::unique_ptr<rl::ObservationEncoder> other_enc;
  if (multimodal) other_enc = rl::make_observation_encoder(name(other), *env, paths);
  Rng init(1);
  rl::ActorCriticPolicy policy(trained->dim(), env->action_space(), rl::ppo_defaults().policy,
                               init);
  for (float& w : policy.params()) w = init.normal(0.0f, 0.2f);
  rl::EvalOptions lazy;
  lazy.episodes = int(p.get_int("episodes"));
  rl::EvalOptions every = lazy;
  every.on_step = [](const rl::StepRecord&) {};  // a traced evaluation renders every step

  nlohmann::json out{{"env", env->name()},
                     {"repr", rep},
                     {"train", train},
                     {"episodes", lazy.episodes},
                     {"threads", nn::num_threads()}};
  {  // warm-up: the first evaluation allocates what the timed ones reuse
    rl::SensorModel m(*trained, other_enc.get(), {});
    rl::EvalOptions one = lazy;
    one.episodes = 1;
    rl::evaluate_policy(policy, *env, m, one);
  }
  double lazy_s = 0, every_s = 0;
  for (const rl::SensorCondition& c : conditions(p.get("preset"), multimodal)) {
    rl::SensorModel m(*trained, other_enc.get(), c);
    const Timed a = timed_eval(policy, *env, m, lazy);
    const Timed b = timed_eval(policy, *env, m, every);
    const double steps = a.result.mean_length * lazy.episodes;
    const bool same = a.result.returns == b.result.returns;
    lazy_s += a.seconds;
    every_s += b.seconds;
    out["conditions"][c.label()] = {{"on_demand_steps_per_s", steps / a.seconds},
                                    {"every_step_steps_per_s", steps / b.seconds},
                                    {"mean_length", a.result.mean_length},
                                    {"same_returns", same}};
    if (!p.get_flag("json"))
      std::printf("%-16s on demand %8.0f steps/s   every step %8.0f steps/s   %s\n",
                  c.label().c_str(), steps / a.seconds, steps / b.seconds,
                  same ? "same returns" : "RETURNS DIFFER");
  }
  out["on_demand_seconds"] = lazy_s;
  out["every_step_seconds"] = every_s;
  if (p.get_flag("json"))
    std::printf("%s\n", out.dump(2).c_str());
  else
    std::printf("all conditions: %.1f s on demand, %.1f s every step\n", lazy_s, every_s);
  return 0;
}

const CommandRegistrar kBenchEval{
    {"bench eval", "evaluation steps/s under failing sensors (images on demand vs every step)",
     run_bench_eval}};

}  // namespace
}  // namespace gwrl::cli
