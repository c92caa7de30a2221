// Held-out evaluation of the representation models: VAE reconstruction, GW translation in
// both directions (class accuracy and per-attribute errors in the environment's units,
// latent and image errors), demi-cycle and cycle errors, and alignment of the two
// modalities in the shared space (mean cosine of pairs, top-1 retrieval in batches of 100).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "envs/dataset.h"
#include "models/avae.h"
#include "models/gw.h"
#include "models/vae.h"
#include "nn/tensor.h"

namespace gwrl::models {

// Named results in report order, e.g. {"tr_v_to_attr/class_accuracy", 0.97}.
using Metrics = std::vector<std::pair<std::string, double>>;
nlohmann::json metrics_json(const Metrics& m);
double metric(const Metrics& m, const std::string& name);  // throws if absent

// Errors of predicted attribute vectors against true ones, in the environment's units
// (envs::EnvSpec::attr_quantities), prefixed with `prefix` + "/". Simple Shapes: class_accuracy,
// x_px, y_px, size_px, rotation_deg, colour_255 (mean absolute errors; rotation the wrapped angle).
// Factory: robot_pos_m, robot_heading_deg, table_pos_m, table_rotation_deg, hue_deg (Euclidean
// distance for positions). Every env also gets mse (over the continuous values).
void add_attribute_errors(Metrics& out, const std::string& prefix, EnvKind kind,
                          const nn::Tensor& predicted, const nn::Tensor& target);

// Mean cosine of paired rows and top-1 retrieval accuracy (both directions averaged) in
// consecutive batches of `batch` pairs (a trailing partial batch is dropped unless it is
// the only one).
void add_alignment(Metrics& out, const std::string& prefix, const nn::Tensor& za,
                   const nn::Tensor& zb, int64_t batch = 100);

// The held-out items used for evaluation: the dataset's held-out split, at most `limit`.
std::vector<int64_t> evaluation_items(const envs::Dataset& data, int64_t limit = 2000);
// Those of `items` whose object shows in the image (envs::Env::object_visible), in order:
// a translation from an image without the table cannot know where the table is.
std::vector<int64_t> visible_items(const envs::Dataset& data, std::span<const int64_t> items);

// recon_mse (per pixel, [0, 1] scale, decoding the posterior mean), kl.
Metrics evaluate_vae(const VaeModel& vae, const envs::Dataset& data,
                     std::span<const int64_t> items);

// v_latents as train_gw takes them ([data.size(), v_dim]); the VAE decodes the
// attr -> v translations for the image error.
Metrics evaluate_gw(const GwModel& gw, const VaeModel& vae, const nn::Tensor& v_latents,
                    const envs::Dataset& data, std::span<const int64_t> items);

Metrics evaluate_avae(const AvaeModel& avae, const envs::Dataset& data,
                      std::span<const int64_t> items);

}  // namespace gwrl::models
