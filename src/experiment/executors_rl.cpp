// Executors of the policy stages (random baseline, policy training, evaluation): adapters
// to src/rl. A policy stage checkpoints its trainer in its directory and resumes from it;
// an eval stage tests a policy on its training modality and, for multimodal models, on
// the other one (zero-shot cross-modal transfer), on the episodes of the random baseline;
// a robust stage tests it under failing sensors (rl/sensor.h) on the first of those episodes.
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "envs/env.h"
#include "experiment/config.h"
#include "experiment/executors_impl.h"
#include "experiment/results.h"
#include "rl/evaluation.h"
#include "rl/observation.h"
#include "rl/policy_checkpoint.h"
#include "rl/rl_config.h"
#include "rl/rl_settings.h"
#include "rl/sensor.h"
#include "rl/train.h"

namespace gwrl::experiment {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

void write_json(const fs::path& p, const json& j) {
  std::ofstream out(p);
  out << j.dump(2) << "\n";
  if (!out) throw std::runtime_error("cannot write " + p.string());
}

json read_json(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  return json::parse(in);
}

// The rl name of a representation seen through a modality: attr, v, gw_attr, clip_v...
std::string repr_name(const std::string& representation, const std::string& modality) {
  if (representation == "attr" || representation == "v") return representation;
  return representation + "_" + modality;
}

rl::ModelPaths model_paths(const StageContext& ctx) {
  rl::ModelPaths p;
  if (ctx.inputs.count("vae")) p.vae = ctx.input("vae") + "/" + kVaeFile;
  if (ctx.inputs.count("model"))
    p.model = ctx.input("model") + "/" +
              (ctx.config.at("representation") == "avae" ? kAvaeFile : kGwFile);
  return p;
}

// The stage's settings as rl's settings table names them.
rl::AlgoConfig algo_config(const json& c) {
  const rl::Algo algo = rl::parse_algo(c.at("algorithm"));
  std::map<std::string, double> s;
  for (const auto& name : rl::algo_settings(algo).names())
    if (c.contains(name)) s[name] = c[name].get<double>();
  return rl::algo_config(algo, s);
}

}  // namespace

void run_random(StageContext& ctx) {
  const auto& c = ctx.config;
  auto env = envs::make_env(c.at("env"));
  rl::EvalOptions o;
  o.episodes = int(c.at("episodes").get<int64_t>());
  o.seed = c.at("seed");
  const rl::EvalResult r = rl::random_policy_return(*env, o);
  write_json(fs::path(ctx.out_dir) / "random.json", {{"env", c.at("env")},
                                                     {"episodes", o.episodes},
                                                     {"seed", o.seed},
                                                     {"mean_return", r.mean_return},
                                                     {"std_return", r.std_return},
                                                     {"returns", r.returns}});
}

void run_policy(StageContext& ctx) {
  const auto& c = ctx.config;
  use_stage_threads(ctx);
  auto env = envs::make_env(c.at("env"));
  const std::string repr = repr_name(c.at("representation"), c.at("train_modality"));
  auto encoder = rl::make_observation_encoder(repr, *env, model_paths(ctx));
  const rl::AlgoConfig algo = algo_config(c);

  std::atomic<bool> stop{false};
  const int64_t total = int64_t(c.at("timesteps").get<double>());
  rl::TrainOptions o;
  o.seed = c.at("seed");
  o.total_steps = total;
  o.threads = 1;
  o.checkpoint_path = ctx.out_dir + "/" + kPolicyFile;
  o.checkpoint_every = std::max<int64_t>(int64_t(algo.n_steps) * algo.n_envs, total / 10);
  o.resume = true;
  o.cancel = &stop;
  o.metrics = [&](int64_t step, std::string_view name, double value) {
    ctx.metrics(step, name, value);
    ctx.progress(double(step) / double(std::max<int64_t>(1, total)));
    if (ctx.cancelled()) stop = true;
  };
  const rl::TrainResult r = rl::train_policy(*env, *encoder, algo, o);
  if (!r.completed) throw StageCancelled();
  write_json(fs::path(ctx.out_dir) / "train.json",
             {{"representation", repr},
              {"timesteps", r.checkpoint.num_timesteps},
              {"resumed", r.resumed},
              {"seconds", r.seconds},
              {"steps_per_second", r.steps_per_second},
              {"ep_rew_mean", std::isfinite(r.ep_rew_mean) ? json(r.ep_rew_mean) : json(nullptr)},
              {"algo", rl::algo_config_to_json(algo)}});
}

// What an evaluation stage (eval, robust) reads: its environment, the trained policy, the
// random baseline's results and the episodes to run.
struct EvalInputs {
  std::unique_ptr<envs::Env> env;
  rl::PolicyCheckpoint policy;
  json random;  // random.json of the random stage
  rl::EvalOptions options;
};

EvalInputs load_eval_inputs(StageContext& ctx) {
  const auto& c = ctx.config;
  use_stage_threads(ctx);
  EvalInputs in{envs::make_env(c.at("env")),
                rl::load_policy_checkpoint(ctx.input("policy") + "/" + kPolicyFile),
                read_json(fs::path(ctx.input("random")) / "random.json"),
                {}};
  in.options.episodes = int(c.at("episodes").get<int64_t>());
  in.options.seed = c.at("eval_seed");
  return in;
}

// One evaluation's figures, as eval.json and robust.json keep them.
json eval_figures_json(const rl::NormalisedEval& n) {
  const rl::EvalResult& r = n.eval;
  return {{"mean_return", r.mean_return},
          {"std_return", r.std_return},
          {"mean_length", r.mean_length},
          {"terminated_fraction", r.terminated_fraction},
          {"normalised_return", n.normalised_return},
          {"returns", r.returns}};
}

void run_eval(StageContext& ctx) {
  const auto& c = ctx.config;
  auto [env, policy, random, o] = load_eval_inputs(ctx);
  const double random_return = random.at("mean_return");
  if (random.at("episodes") != o.episodes || random.at("seed") != o.seed)
    throw std::runtime_error("the random baseline was run on other episodes");
  json out = json::object();
  const auto& tests = c.at("test_modalities");
  std::shared_ptr<const rl::LoadedModels> loaded;  // loaded once for all test modalities
  for (size_t i = 0; i < tests.size(); ++i) {
    ctx.check_cancelled();
    const std::string test = tests[i];
    const std::string repr = repr_name(c.at("representation"), test);
    if (i == 0) loaded = rl::load_models(repr, *env, model_paths(ctx));
    auto encoder = rl::make_observation_encoder_on(repr, *env, loaded);
    const rl::NormalisedEval n =
        rl::evaluate_normalised(*policy.policy, *env, *encoder, o, random_return);
    ctx.results.push_back(eval_result_row(c, test, n.eval.mean_return, random_return));
    out[test] = eval_figures_json(n);
    out[test]["representation"] = repr;
    ctx.progress(double(i + 1) / double(tests.size()));
  }
  write_json(fs::path(ctx.out_dir) / "eval.json", out);
}

void run_robust(StageContext& ctx) {
  const auto& c = ctx.config;
  auto [env, policy, random, o] = load_eval_inputs(ctx);
  const std::vector<double> random_returns = random.at("returns");
  if (random.at("seed") != o.seed || int(random_returns.size()) < o.episodes)
    throw std::runtime_error("the random baseline was run on other episodes");
  // The random policy on the same (first o.episodes) episodes.
  double random_return = 0;
  for (int i = 0; i < o.episodes; ++i) random_return += random_returns[size_t(i)] / o.episodes;

  const std::string train = c.at("train_modality");
  const std::string other = train == "v" ? "attr" : "v";
  const std::string rep = c.at("representation");
  // One load of the models for both modalities' encoders.
  const auto loaded = rl::load_models(repr_name(rep, train), *env, model_paths(ctx));
  auto trained = rl::make_observation_encoder_on(repr_name(rep, train), *env, loaded);
  std::unique_ptr<rl::ObservationEncoder> other_encoder;
  if (!is_unimodal(rep))
    other_encoder = rl::make_observation_encoder_on(repr_name(rep, other), *env, loaded);
  json out = json::array();
  const auto& conditions = c.at("conditions");
  for (size_t i = 0; i < conditions.size(); ++i) {
    ctx.check_cancelled();
    const std::string setting = conditions[i].at("setting");
    const double level = conditions[i].at("level");
    rl::SensorModel sensors(*trained, other_encoder.get(),
                            {rl::parse_sensor_setting(setting), level});
    const rl::NormalisedEval n =
        rl::evaluate_normalised(*policy.policy, *env, sensors, o, random_return);
    ctx.results.push_back(
        robust_result_row(c, setting, level, o.episodes, n.eval.mean_return, random_return));
    json figures = eval_figures_json(n);
    figures["setting"] = setting;
    figures["level"] = level;
    figures["label"] = sensors.condition().label();
    figures["random_return"] = random_return;
    out.push_back(std::move(figures));
    ctx.progress(double(i + 1) / double(conditions.size()));
  }
  write_json(fs::path(ctx.out_dir) / "robust.json", out);
}

}  // namespace gwrl::experiment
