// `gwrl train policy`: trains a PPO or A2C policy (SB3 semantics, docs/design.md section 7) on
// one observation representation of an environment and writes a policy checkpoint.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "cli/command.h"
#include "cli/setting_flags.h"
#include "envs/env.h"
#include "nn/threads.h"
#include "rl/observation.h"
#include "rl/rl_settings.h"
#include "rl/train.h"
#include "util/args.h"
#include "util/settings.h"

namespace gwrl::cli {
namespace {

// One flag per setting of rl's table, under the setting's name, but `algo` (--algo picks
// the preset).
const std::vector<SettingFlag>& setting_flags() {
  static const std::vector<SettingFlag> f = flags_named_as_settings(rl::rl_settings(), {"algo"});
  return f;
}

// "a=1,b=64,64,c=x" as a=1, b=64,64 and c=x: a piece without '=' continues a list.
std::vector<std::string> split_overrides(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string piece;
  while (std::getline(ss, piece, ','))
    if (piece.find('=') == std::string::npos && !out.empty())
      out.back() += "," + piece;
    else if (!piece.empty())
      out.push_back(piece);
  return out;
}

// The algorithm config: preset, then a JSON file, then --set overrides, then the settings'
// own flags (--lr 3e-4), each read by rl's settings table.
rl::AlgoConfig build_config(const ArgParser& p) {
  const std::string algo = p.get("algo");
  rl::parse_algo(algo);  // names the known ones on a typo
  const std::string preset =
      p.given("preset") ? p.get("preset") : (algo == "ppo" ? "authors-ppo" : "a2c");
  rl::AlgoConfig c = rl::algo_preset(preset);
  if (rl::algo_name(c.algo) != algo)
    throw UsageError("gwrl train policy: preset '" + preset + "' is not a " + algo + " preset");
  if (p.given("config")) {
    std::ifstream in(p.get("config"));
    if (!in) throw std::runtime_error("cannot read config file " + p.get("config"));
    const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_discarded())
      throw std::runtime_error("config file " + p.get("config") + " is not JSON");
    c = rl::algo_config_from_json(j, c, p.get("config"));
  }
  if (p.given("set"))
    for (const auto& kv : split_overrides(p.get("set"))) rl::apply_override(c, kv);
  c = rl::algo_config_from_json(read_setting_flags(p, rl::rl_settings(), setting_flags(),
                                                   rl::algo_config_to_json(c), "gwrl train policy"),
                                c, "");
  c.validate();
  return c;
}

// The run's length: the policy stages' setting (rl_settings.h), under its name.
const Setting& timesteps() { return *rl::ppo_settings().find("timesteps"); }

int64_t read_timesteps(const ArgParser& p) {
  try {
    return timesteps().check(timesteps().parse_text(p.get("timesteps")), "").get<int64_t>();
  } catch (const SettingError& e) {
    throw UsageError("gwrl train policy: --timesteps: " + e.message);
  }
}

int run_train_policy(const std::vector<std::string>& args) {
  ArgParser p("gwrl train policy",
              "train a PPO/A2C policy on one observation representation (SB3 semantics)");
  p.option("env", "simple-shapes", environment_help())
      .option("obs", "attr", "observation: attr, v, gw_attr, gw_v, gw_nocycle_*, clip_*, avae_*")
      .option("algo", "ppo", "ppo or a2c")
      .option("preset", "",
              "hyper-parameters: authors-ppo (default for ppo), ppo (SB3 defaults), a2c")
      .option("config", "", "JSON file of hyper-parameter overrides (fields of rl::AlgoConfig)")
      .option("set", "", "overrides name=value[,name=value...], e.g. gamma=0.99,pi_hidden=32,32")
      .option("timesteps", timesteps().default_json("").dump(),
              timesteps().help + " (rounded up to whole rollouts)")
      .option("seed", "0", "seed of the policy init, actions and episodes")
      .option("threads", "1",
              "threads for the observation encoders (nn kernels; on a busy "
              "machine 1 is fastest)")
      .option("grad-threads", "1",
              "threads for PPO/A2C minibatch gradients (results do not "
              "depend on it; 1 is fastest on a busy machine)")
      .option("out", "policy.ckpt", "policy checkpoint to write")
      .option("checkpoint-every", "0", "also checkpoint every N steps (0: only at the end)")
      .option("vae", "", "image VAE checkpoint (v and *_v observations)")
      .option("model", "", "multimodal model checkpoint (gw*, clip, avae observations)")
      .option("metrics", "", "append every metric as JSON lines to this file")
      .option("log-interval", "", "print a line every N iterations (SB3: 1 for ppo, 100 for a2c)")
      .flag("resume", "continue from --out if it exists (same run settings required)")
      .flag("quiet", "no progress bar or per-iteration lines")
      .flag("json", "print a JSON summary at the end")
      .flag("print-config", "print the resolved algorithm config as JSON and stop");
  add_setting_flags(p, rl::rl_settings(), setting_flags(), "default: the preset's");
  if (!p.parse(args)) return 0;
  rl::AlgoConfig config;
  try {
    config = build_config(p);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("gwrl train policy: ") + e.what());
  }
  if (p.get_flag("print-config")) {
    std::printf("%s\n", rl::algo_config_to_json(config).dump(2).c_str());
    return 0;
  }
  const auto env = envs::make_env(p.get("env"));
  auto encoder = rl::make_observation_encoder(p.get("obs"), *env, {p.get("vae"), p.get("model")});
  rl::TrainOptions o;
  o.seed = static_cast<uint64_t>(p.get_int("seed"));
  o.total_steps = read_timesteps(p);
  nn::set_num_threads(static_cast<int>(p.get_int("threads")));
  o.threads = static_cast<int>(p.get_int("grad-threads"));
  o.checkpoint_path = p.get("out");
  o.checkpoint_every = p.get_int("checkpoint-every");
  o.resume = p.get_flag("resume");
  const bool quiet = p.get_flag("quiet");
  o.progress = !quiet;
  const int64_t log_interval = p.given("log-interval") ? p.get_int("log-interval")
                                                       : (config.algo == rl::Algo::ppo ? 1 : 100);
  if (log_interval < 1) throw UsageError("gwrl train policy: --log-interval must be >= 1");
  std::ofstream metrics_file;
  if (p.given("metrics")) {
    metrics_file.open(p.get("metrics"), std::ios::app);
    if (!metrics_file) throw std::runtime_error("cannot open metrics file " + p.get("metrics"));
  }
  std::map<std::string, double> latest;
  int64_t iterations = 0;
  o.metrics = [&](int64_t step, std::string_view name, double value) {
    if (metrics_file.is_open())
      metrics_file << nlohmann::json{{"step", step}, {"name", name}, {"value", value}}.dump()
                   << "\n";
    latest[std::string(name)] = value;
    if (name != "train/n_updates" || quiet) return;
    if (++iterations % log_interval != 0) return;
    auto get = [&](const char* k) { return latest.count(k) ? latest[k] : NAN; };
    std::fprintf(stderr,
                 "steps %9lld  ep_rew_mean %9.1f  ep_len_mean %6.1f  fps %7.0f  value_loss %9.3g"
                 "  entropy_loss %7.3f  approx_kl %8.2g  clip_frac %5.3f  expl_var %6.3f\n",
                 static_cast<long long>(step), get("rollout/ep_rew_mean"),
                 get("rollout/ep_len_mean"), get("time/fps"), get("train/value_loss"),
                 get("train/entropy_loss"), get("train/approx_kl"), get("train/clip_fraction"),
                 get("train/explained_variance"));
  };
  const rl::TrainResult r = rl::train_policy(*env, *encoder, config, o);
  if (p.get_flag("json")) {
    std::printf("%s\n", nlohmann::json{{"checkpoint", o.checkpoint_path},
                                       {"env", env->name()},
                                       {"obs", encoder->spec().name},
                                       {"algo", rl::algo_name(config.algo)},
                                       {"seed", o.seed},
                                       {"timesteps", r.checkpoint.num_timesteps},
                                       {"seconds", r.seconds},
                                       {"steps_per_second", r.steps_per_second},
                                       {"ep_rew_mean", r.ep_rew_mean},
                                       {"resumed", r.resumed},
                                       {"config", rl::algo_config_to_json(config)}}
                            .dump(2)
                            .c_str());
  } else {
    std::printf(
        "trained %s on %s/%s: %lld steps in %.1f s (%.0f steps/s), ep_rew_mean %.1f -> %s\n",
        rl::algo_name(config.algo).c_str(), env->name().c_str(), encoder->spec().name.c_str(),
        static_cast<long long>(r.checkpoint.num_timesteps), r.seconds, r.steps_per_second,
        r.ep_rew_mean, o.checkpoint_path.c_str());
  }
  return r.completed ? 0 : 1;
}

const CommandRegistrar kTrainPolicy{
    {"train policy", "train a PPO/A2C policy on one observation representation", run_train_policy}};

}  // namespace
}  // namespace gwrl::cli
