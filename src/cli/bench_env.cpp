// `gwrl bench env`: single-thread throughput of every registered environment, stepping
// with uniform random actions, without images (steps/s) and with them (render/s).
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/command.h"
#include "envs/env.h"
#include "envs/random_policy.h"
#include "util/args.h"

namespace gwrl::cli {
namespace {

// Steps per second over at least `seconds` of wall time, resetting at episode ends.
double measure(envs::Env& env, bool render, double seconds, uint64_t seed) {
  env.set_render(render);
  const envs::ActionSpace space = env.action_space();
  std::vector<float> action(size_t(space.discrete ? 1 : space.n));
  Rng rng(seed);
  int64_t episode = 0, steps = 0;
  env.reset(envs::episode_seed(seed, episode++));
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  double elapsed = 0;
  while (elapsed < seconds) {
    for (int i = 0; i < 256; ++i) {
      envs::sample_uniform_action(space, rng, action.data());
      const envs::StepResult r = env.step(action);
      if (r.terminated || r.truncated) env.reset(envs::episode_seed(seed, episode++));
      ++steps;
    }
    elapsed = std::chrono::duration<double>(clock::now() - start).count();
  }
  return double(steps) / elapsed;
}

std::string key_prefix(std::string name) {
  for (char& c : name)
    if (c == '-') c = '_';
  return name;
}

int run_bench_env(const std::vector<std::string>& args) {
  ArgParser p("gwrl bench env", "environment steps/s without and with rendering (one thread)");
  p.option("env", "", "only this environment (default: every registered one)")
      .option("seconds", "1.0", "wall time per measurement")
      .option("seed", "0", "seed of the episodes and actions")
      .flag("json", "print one JSON object instead of a table");
  if (!p.parse(args)) return 0;
  const double seconds = p.get_double("seconds");
  if (!(seconds > 0)) throw UsageError("gwrl bench env: --seconds must be positive");
  std::vector<std::string> names = envs::env_names();
  if (p.given("env")) names = {p.get("env")};
  nlohmann::json out = nlohmann::json::object();
  for (const auto& name : names) {
    auto env = envs::make_env(name);
    const auto seed = uint64_t(p.get_int("seed"));
    const double steps = measure(*env, false, seconds, seed);
    const double renders = measure(*env, true, seconds, seed);
    const std::string key = key_prefix(name);
    out[key + "_steps_per_s"] = steps;
    out[key + "_render_per_s"] = renders;
    if (!p.get_flag("json"))
      std::printf("%-16s %12.0f steps/s (attributes)  %12.0f steps/s (with %dx%d image)\n",
                  name.c_str(), steps, renders, env->image_size(), env->image_size());
  }
  if (p.get_flag("json")) std::printf("%s\n", out.dump(2).c_str());
  return 0;
}

const CommandRegistrar kBenchEnv{
    {"bench env", "environment throughput, steps/s with and without images", run_bench_env}};

}  // namespace
}  // namespace gwrl::cli
