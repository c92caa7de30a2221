// A trained representation model's directory, as `gwrl train vae|gw|avae` and the
// pipeline's model stages both write it: config.json, the model file (which replaces the
// resumable training checkpoint), for a VAE the latents of every dataset item, and the
// held-out report (model_report.h). One sequence, so the two cannot drift.
#pragma once

#include <cstdint>
#include <string>

#include "envs/dataset.h"
#include "models/avae.h"
#include "models/evaluation.h"
#include "models/gw.h"
#include "models/model_config.h"
#include "models/trainer_common.h"
#include "models/vae.h"
#include "nn/tensor.h"

namespace gwrl::models {

inline constexpr const char* kVaeFile = "vae.gwck";
inline constexpr const char* kGwFile = "gw.gwck";
inline constexpr const char* kAvaeFile = "avae.gwck";
inline constexpr const char* kLatentsFile = "latents.bin";

// Each trains with `options` (checkpoints in options.checkpoint_dir), writes `dir` and
// returns the model with its report on `eval_items` held-out items (evaluation_items).
struct TrainedVae {
  VaeModel model;
  Metrics report;
};
TrainedVae train_vae_into(const std::string& dir, const envs::Dataset& data,
                          const VaeConfig& config, const TrainOptions& options, int64_t eval_items);

// A VAE directory's model and the latents of every item of `data`. The pipeline's GW
// stages read the latents the VAE stage wrote (`compute_if_missing` false: a VAE stage's
// output is never written to); `gwrl train gw` computes and caches them if absent.
struct VaeLatents {
  VaeModel vae;
  nn::Tensor latents;  // [data.size(), latent]
};
VaeLatents load_vae_latents(const std::string& vae_dir, const envs::Dataset& data,
                            bool compute_if_missing, bool progress = false);

struct TrainedGw {
  GwModel model;
  Metrics report;
};
TrainedGw train_gw_into(const std::string& dir, const VaeLatents& vae, const envs::Dataset& data,
                        const GwConfig& config, const TrainOptions& options, int64_t eval_items);

struct TrainedAvae {
  AvaeModel model;
  Metrics report;
};
TrainedAvae train_avae_into(const std::string& dir, const envs::Dataset& data, Regime regime,
                            const AvaeConfig& config, const TrainOptions& options,
                            int64_t eval_items);

}  // namespace gwrl::models
