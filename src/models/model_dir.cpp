// The train-save-report sequence of a model directory (see model_dir.h).
#include "models/model_dir.h"

#include <filesystem>

#include "models/latents.h"
#include "models/model_report.h"

namespace gwrl::models {
namespace {

// The final model file replaces the resumable checkpoint; config.json records the settings.
template <class Model, class Config>
void save_into(const std::string& dir, const Model& model, const char* file, const Config& config,
               const TrainOptions& options) {
  model.save(dir + "/" + file);
  if (!options.checkpoint_dir.empty())
    std::filesystem::remove(checkpoint_file(options.checkpoint_dir));
  write_json_file(dir + "/config.json", to_json(config));
}

}  // namespace

TrainedVae train_vae_into(const std::string& dir, const envs::Dataset& data,
                          const VaeConfig& config, const TrainOptions& options,
                          int64_t eval_items) {
  VaeModel vae = train_vae(data, config, options);
  save_into(dir, vae, kVaeFile, config, options);
  // Every item's latent, once, for the GWs of both regimes (and the report's probe).
  const nn::Tensor latents = cached_latents(vae, data, dir + "/" + kLatentsFile, options.progress);
  Metrics report = write_vae_report(vae, data, evaluation_items(data, eval_items), dir, &latents);
  return {std::move(vae), std::move(report)};
}

VaeLatents load_vae_latents(const std::string& vae_dir, const envs::Dataset& data,
                            bool compute_if_missing, bool progress) {
  VaeModel vae = VaeModel::load(vae_dir + "/" + kVaeFile);
  const std::string path = vae_dir + "/" + kLatentsFile;
  nn::Tensor latents = compute_if_missing ? cached_latents(vae, data, path, progress)
                                          : load_latents(path, latents_key(vae, data));
  return {std::move(vae), std::move(latents)};
}

TrainedGw train_gw_into(const std::string& dir, const VaeLatents& vae, const envs::Dataset& data,
                        const GwConfig& config, const TrainOptions& options, int64_t eval_items) {
  GwModel gw = train_gw(vae.latents, data, config, options);
  save_into(dir, gw, kGwFile, config, options);
  Metrics report =
      write_gw_report(gw, vae.vae, vae.latents, data, evaluation_items(data, eval_items), dir);
  return {std::move(gw), std::move(report)};
}

TrainedAvae train_avae_into(const std::string& dir, const envs::Dataset& data, Regime regime,
                            const AvaeConfig& config, const TrainOptions& options,
                            int64_t eval_items) {
  AvaeModel avae = train_avae(data, regime, config, options);
  save_into(dir, avae, kAvaeFile, config, options);
  Metrics report = write_avae_report(avae, data, evaluation_items(data, eval_items), dir);
  return {std::move(avae), std::move(report)};
}

}  // namespace gwrl::models
