// Executors of the representation-model stages (vae, gw, avae): a stage's settings, as
// models' settings tables name them, to the trainers of src/models, with their checkpoints in the
// stage directory (resumed after a crash), metrics and progress forwarded to the run store, and
// cancellation raised from the trainer's metrics callback.
#include "envs/dataset.h"
#include "experiment/executors_impl.h"
#include "models/model_config.h"
#include "models/model_dir.h"
#include "models/model_settings.h"

namespace gwrl::experiment {
using nlohmann::json;

namespace {

// Trainer options for a stage: checkpoints in its directory, resumed when present;
// metrics to the store; progress from the step; cancellation thrown from the callback.
models::TrainOptions train_options(StageContext& ctx, int64_t total_steps) {
  models::TrainOptions o;
  o.seed = ctx.config.at("seed");
  o.progress = false;
  o.checkpoint_dir = ctx.out_dir;
  o.checkpoint_every = std::max<int64_t>(100, total_steps / 10);
  o.resume = true;
  o.log_every = std::max<int64_t>(1, std::min<int64_t>(50, total_steps / 20));
  o.metrics = [&ctx, total_steps](int64_t step, std::string_view name, double value) {
    ctx.metrics(step, name, value);
    ctx.progress(double(step) / double(std::max<int64_t>(1, total_steps)));
    ctx.check_cancelled();
  };
  return o;
}

// The settings of a stage's config that `table` declares (the stage config also holds the
// env, seed, regime...).
models::Settings stage_settings(const json& c, const SettingTable& table) {
  models::Settings s;
  for (const auto& name : table.names())
    if (c.contains(name)) s[name] = c[name].get<double>();
  return s;
}

constexpr int64_t kEvalItems = 1000;  // held-out items of each stage's eval.json

}  // namespace

void run_vae(StageContext& ctx) {
  const auto& c = ctx.config;
  use_stage_threads(ctx);
  const models::VaeConfig config =
      models::vae_config(c.at("env"), stage_settings(c, models::vae_settings()));
  models::validate(config);
  const envs::Dataset data(ctx.input("dataset"));
  models::train_vae_into(ctx.out_dir, data, config, train_options(ctx, config.steps), kEvalItems);
}

void run_gw(StageContext& ctx) {
  const auto& c = ctx.config;
  use_stage_threads(ctx);
  const auto variant = models::gw_variant(c.at("variant"));
  const auto regime = models::regime(c.at("regime"));
  models::GwConfig config =
      models::gw_config(c.at("env"), variant, regime, stage_settings(c, models::gw_settings()));
  // The stage's coefficients (stages.cpp: the cycle weights were cycles_full / cycles_low).
  const auto& k = c.at("coefficients");
  config.coefficients = {float(k[0].get<double>()), float(k[1].get<double>()),
                         float(k[2].get<double>()), float(k[3].get<double>())};
  models::validate(config);
  const envs::Dataset data(ctx.input("dataset"));
  const models::VaeLatents vae = models::load_vae_latents(ctx.input("vae"), data, false);
  models::train_gw_into(ctx.out_dir, vae, data, config, train_options(ctx, config.steps),
                        kEvalItems);
}

void run_avae(StageContext& ctx) {
  const auto& c = ctx.config;
  use_stage_threads(ctx);
  const models::AvaeConfig config =
      models::avae_config(c.at("env"), stage_settings(c, models::avae_settings()));
  models::validate(config);
  const envs::Dataset data(ctx.input("dataset"));
  const auto regime = models::regime(c.at("regime"));
  models::train_avae_into(ctx.out_dir, data, regime, config, train_options(ctx, config.steps),
                          kEvalItems);
}

}  // namespace gwrl::experiment
