// Stage executors (see executors.h): adapters to envs, models and rl.
#include "experiment/executors.h"

#include <filesystem>
#include <fstream>

#include "envs/dataset.h"
#include "envs/env.h"
#include "experiment/figures.h"
#include "experiment/results.h"
#include "util/rng.h"

namespace gwrl::experiment {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

int64_t iparam(const json& c, const char* key) { return int64_t(c.at(key).get<double>()); }

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + p.string());
}

json read_json_file(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  return json::parse(in);
}

void run_dataset(StageContext& ctx) {
  const auto& c = ctx.config;
  auto env = envs::make_env(c.at("env"));
  envs::DatasetSpec spec;
  spec.size = iparam(c, "size");
  spec.held_out_size = iparam(c, "held_out");
  spec.paired_fraction = 1.0;  // the low regime's pairs are chosen when training
  spec.seed = c.at("seed");
  spec.threads = ctx.threads;
  ctx.progress(0.0);
  envs::generate_dataset(*env, spec, ctx.out_dir, false);
  ctx.progress(1.0);
}

void run_random(StageContext& ctx) {
  const auto& c = ctx.config;
  const auto returns = random_policy_returns(c.at("env"), c.at("episodes"), c.at("seed"));
  double mean = 0;
  for (double r : returns) mean += r / double(returns.size());
  write_text(fs::path(ctx.out_dir) / "random.json",
             json{{"env", c.at("env")}, {"mean_return", mean}, {"returns", returns}}.dump(2));
}

void run_report(StageContext& ctx) {
  std::vector<store::ResultRow> rows;
  for (const auto& [role, dir] : ctx.inputs) {
    const json a = read_json_file(fs::path(dir) / "results.json");
    for (const auto& j : a) {
      store::ResultRow r;
      r.env = j.at("env");
      r.regime = j.at("regime");
      r.model = j.at("model");
      r.algorithm = j.at("algorithm");
      r.seed = j.at("seed");
      r.train_modality = j.at("train_modality");
      r.test_modality = j.at("test_modality");
      r.episodes = j.at("episodes");
      r.mean_return = j.at("mean_return");
      r.random_return = j.at("random_return");
      r.normalised_return = j.at("normalised_return");
      rows.push_back(r);
    }
  }
  const auto aggs = aggregate_results(rows);
  write_text(fs::path(ctx.out_dir) / "results.csv", results_csv(rows));
  write_text(fs::path(ctx.out_dir) / "results.md", results_markdown(aggs));
  write_text(fs::path(ctx.out_dir) / "summary.json", results_json(rows, aggs).dump(2));
  write_figures(aggs, ctx.out_dir);
}

Executor unavailable(const std::string& what) {
  return [what](StageContext& ctx) {
    throw std::runtime_error("stage " + ctx.key + ": " + what + " is not built into this gwrl yet");
  };
}

}  // namespace

uint64_t episode_seed(uint64_t eval_seed, int64_t episode) {
  return mix_seed(mix_seed(eval_seed, 0x5eed), uint64_t(episode));
}

std::vector<double> random_policy_returns(const std::string& env_name, int64_t episodes, uint64_t seed) {
  auto env = envs::make_env(env_name);
  env->set_render(false);
  const auto space = env->action_space();
  std::vector<double> returns;
  std::vector<float> action(space.discrete ? 1 : size_t(space.n));
  for (int64_t e = 0; e < episodes; ++e) {
    env->reset(episode_seed(seed, e));
    Rng rng(mix_seed(episode_seed(seed, e), 0xac7));
    double total = 0;
    for (int t = 0; t < env->max_steps() + 1; ++t) {
      if (space.discrete)
        action[0] = float(rng.randint(0, space.n - 1));
      else
        for (auto& a : action) a = rng.uniform(space.low, space.high);
      const auto r = env->step(action);
      total += r.reward;
      if (r.terminated || r.truncated) break;
    }
    returns.push_back(total);
  }
  return returns;
}

ExecutorMap default_executors() {
  ExecutorMap m;
  m["dataset"] = run_dataset;
  m["random"] = run_random;
  m["report"] = run_report;
  m["vae"] = unavailable("VAE training (src/models)");
  m["gw"] = unavailable("GW training (src/models)");
  m["avae"] = unavailable("AVAE training (src/models)");
  m["policy"] = unavailable("policy training (src/rl)");
  m["eval"] = unavailable("policy evaluation (src/rl)");
  return m;
}

}  // namespace gwrl::experiment
