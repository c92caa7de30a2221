// What a trained representation model leaves in its directory besides the model file:
// the held-out evaluation (eval.json, see evaluation.h) and its pictures (see pictures.h).
// `gwrl train`, `gwrl eval` and the pipeline's model stages all write it through here.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "envs/dataset.h"
#include "models/avae.h"
#include "models/evaluation.h"
#include "models/gw.h"
#include "models/vae.h"
#include "nn/tensor.h"

namespace gwrl::models {

// Each writes DIR/eval.json from `items` (see evaluation_items) and returns the metrics.
// VAE: the linear probe of its latent too (probe_vae, scored on `items`; `latents` as
// probe_vae takes them), traversal.png (of the first item) and reconstructions.png (up to
// 32 items).
Metrics write_vae_report(const VaeModel& vae, const envs::Dataset& data,
                         const std::vector<int64_t>& items, const std::string& dir,
                         const nn::Tensor* latents = nullptr);
// GW and AVAE: scored on those of `items` whose object shows (visible_items; how many were
// left out is eval_items/not_visible), and translations.png (up to 8 of them). `latents`
// are the VAE latents of every dataset item, as cached_latents gives them.
Metrics write_gw_report(const GwModel& gw, const VaeModel& vae, const nn::Tensor& latents,
                        const envs::Dataset& data, const std::vector<int64_t>& items,
                        const std::string& dir);
Metrics write_avae_report(const AvaeModel& avae, const envs::Dataset& data,
                          const std::vector<int64_t>& items, const std::string& dir);

}  // namespace gwrl::models
