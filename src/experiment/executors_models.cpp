// Executors of the representation-model stages (vae, gw, avae): adapters from a stage's
// settings to the trainers of src/models, with their checkpoints in the stage directory
// (resumed after a crash), metrics and progress forwarded to the run store, and
// cancellation raised from the trainer's metrics callback.
#include "experiment/executors_impl.h"

#include <filesystem>

#include "envs/dataset.h"
#include "models/avae.h"
#include "models/evaluation.h"
#include "models/gw.h"
#include "models/latents.h"
#include "models/model_config.h"
#include "models/model_report.h"
#include "models/vae.h"
#include "nn/threads.h"

namespace gwrl::experiment {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

int64_t as_int(const json& c, const char* key) { return int64_t(c.at(key).get<double>()); }
float as_float(const json& c, const char* key) { return float(c.at(key).get<double>()); }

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

void remove_training_checkpoint(const StageContext& ctx) {
  fs::remove(models::checkpoint_file(ctx.out_dir));  // the final model file replaces it
}

// The stage settings the two VAE stages (vae, avae) share, over the cpu preset.
template <class Config>
void read_vae_settings(const json& c, Config& config) {
  config.latent_dim = int(as_int(c, "latent"));
  config.width = int(as_int(c, "width"));
  config.beta = as_float(c, "beta");
}

// The optimiser settings of every model stage.
template <class Config>
void read_optimiser_settings(const json& c, Config& config) {
  config.lr = as_float(c, "lr");
  config.batch_size = as_int(c, "batch_size");
  config.steps = as_int(c, "steps");
}

// The final model file replaces the resumable checkpoint; config.json records what the
// stage's settings became.
template <class Model, class Config>
void save_trained(const StageContext& ctx, const Model& model, const char* file, const Config& config) {
  model.save(ctx.out_dir + "/" + file);
  remove_training_checkpoint(ctx);
  models::write_json_file(ctx.out_dir + "/config.json", models::to_json(config));
}

constexpr int64_t kEvalItems = 1000;  // held-out items of each stage's eval.json

}  // namespace

void run_vae(StageContext& ctx) {
  const auto& c = ctx.config;
  nn::set_num_threads(ctx.threads);
  models::VaeConfig config = models::vae_preset(c.at("env"), "cpu");
  read_vae_settings(c, config);
  read_optimiser_settings(c, config);
  models::validate(config);
  const envs::Dataset data(ctx.input("dataset"));
  const models::VaeModel vae = models::train_vae(data, config, train_options(ctx, config.steps));
  save_trained(ctx, vae, kVaeFile, config);
  // Every item's latent, once, for the GW stages of both regimes.
  const nn::Tensor latents = models::cached_latents(vae, data, ctx.out_dir + "/" + kLatentsFile, false);
  models::write_vae_report(vae, data, models::evaluation_items(data, kEvalItems), ctx.out_dir,
                           &latents);
}

void run_gw(StageContext& ctx) {
  const auto& c = ctx.config;
  nn::set_num_threads(ctx.threads);
  const auto variant = models::gw_variant(c.at("variant"));
  const auto regime = models::regime(c.at("regime"));
  models::GwConfig config = models::gw_preset(c.at("env"), "cpu", variant, regime);
  const auto& k = c.at("coefficients");
  config.coefficients = {float(k[0].get<double>()), float(k[1].get<double>()), float(k[2].get<double>()),
                         float(k[3].get<double>())};
  config.gw_dim = int(as_int(c, "size"));
  config.hidden = int(as_int(c, "hidden"));
  config.layers = int(as_int(c, "layers"));
  read_optimiser_settings(c, config);
  config.lr_schedule = as_int(c, "cosine_lr") ? "cosine" : "constant";
  config.cycle_warmup = as_float(c, "cycle_warmup");
  models::validate(config);
  const envs::Dataset data(ctx.input("dataset"));
  const models::VaeModel vae = models::VaeModel::load(ctx.input("vae") + "/" + kVaeFile);
  const nn::Tensor latents =
      models::load_latents(ctx.input("vae") + "/" + kLatentsFile, models::latents_key(vae, data));
  const models::GwModel gw = models::train_gw(latents, data, config, train_options(ctx, config.steps));
  save_trained(ctx, gw, kGwFile, config);
  models::write_gw_report(gw, vae, latents, data, models::evaluation_items(data, kEvalItems),
                          ctx.out_dir);
}

void run_avae(StageContext& ctx) {
  const auto& c = ctx.config;
  nn::set_num_threads(ctx.threads);
  models::AvaeConfig config = models::avae_preset(c.at("env"), "cpu");
  read_vae_settings(c, config);
  config.attr_hidden = int(as_int(c, "hidden"));
  config.cross_kl = as_float(c, "lambda");
  read_optimiser_settings(c, config);
  models::validate(config);
  const envs::Dataset data(ctx.input("dataset"));
  const auto regime = models::regime(c.at("regime"));
  const models::AvaeModel avae = models::train_avae(data, regime, config, train_options(ctx, config.steps));
  save_trained(ctx, avae, kAvaeFile, config);
  models::write_avae_report(avae, data, models::evaluation_items(data, kEvalItems), ctx.out_dir);
}

}  // namespace gwrl::experiment
