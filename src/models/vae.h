// The image beta-VAE of each environment (docs/design.md section 4, the paper's "Model
// Parameters"): a 4-conv encoder to a diagonal Gaussian posterior and a transposed-conv
// decoder with a sigmoid output; loss 0.5 * sum of squared pixel errors + beta *
// KL(q || N(0, I)) per image. Its posterior mean is the unimodal visual latent the GW and the
// policies use.
#pragma once

#include <cstdint>
#include <string>

#include "envs/dataset.h"
#include "models/model_config.h"
#include "models/trainer_common.h"
#include "nn/autodiff.h"
#include "nn/layers.h"
#include "nn/module.h"

namespace gwrl::models {

struct Posterior {
  nn::Var mean, logvar;  // [N, latent]
};

// Conv k4 s2 p1 (no bias) - BN - ReLU x4 with w/8, w/4, w/2, w channels, flatten, one
// Linear to the mean and one to the log-variance. 32x32 -> 2x2 (Simple Shapes) or
// 128x128 -> 8x8 (Factory).
struct ImageEncoder : nn::Module {
  ImageEncoder() = default;
  ImageEncoder(EnvKind kind, int width, int latent, Rng& rng);
  Posterior forward(const nn::Var& images);  // [N, 3, H, W] in [0, 1]
  void children(nn::ChildList& out) override;
  nn::Conv2d convs[4];
  nn::BatchNorm norms[4];
  nn::Linear to_mean, to_logvar;
};

// Simple Shapes: z as a 1x1 map -> ConvT k8 (w, 8x8) -> ConvT k4 s2 p1 (w/2, 16x16) ->
// ConvT k4 s2 p1 (w/4, 32x32), each BN-ReLU -> zero-pad right/bottom -> Conv k4 s1 p1 to 3
// channels -> sigmoid. Factory: Linear to 8x8 x w/2 (BN-ReLU) -> 4x [ConvT k4 s2 p1 - BN -
// ReLU] halving the channels up to 128x128 -> Conv k3 s1 p1 to 3 channels -> sigmoid.
struct ImageDecoder : nn::Module {
  ImageDecoder() = default;
  ImageDecoder(EnvKind kind, int width, int latent, Rng& rng);
  nn::Var forward(const nn::Var& z);  // [N, latent] -> [N, 3, H, W]
  void children(nn::ChildList& out) override;
  EnvKind kind = EnvKind::kSimpleShapes;
  int width = 0;
  nn::Linear from_latent;  // Factory only
  nn::BatchNorm from_latent_norm;
  std::vector<nn::ConvTranspose2d> deconvs;
  std::vector<nn::BatchNorm> norms;
  nn::Conv2d to_rgb;
};

// Switches a module to evaluation mode (batch-norm running statistics) for a scope and
// restores its previous mode.
class EvalScope {
 public:
  explicit EvalScope(nn::Module& m) : m_(m), was_training_(m.training()) { m_.set_training(false); }
  ~EvalScope() { m_.set_training(was_training_); }
  EvalScope(const EvalScope&) = delete;
  EvalScope& operator=(const EvalScope&) = delete;

 private:
  nn::Module& m_;
  bool was_training_;
};

// Per-image 0.5 * sum of squared errors, averaged over the batch; `pixel_weights` ([N, 1, H, W],
// object_weights) weigh each pixel's squared error in every channel, null = 1.
nn::Var half_sse_per_item(const nn::Var& prediction, const nn::Var& target,
                          const nn::Tensor* pixel_weights = nullptr);
// mean + exp(logvar / 2) * noise, noise ~ N(0, I) from rng.
nn::Var reparameterise(const Posterior& q, Rng& rng);

struct VaeNet : nn::Module {
  void children(nn::ChildList& out) override;
  ImageEncoder encoder;
  ImageDecoder decoder;
};

// A trained (or freshly initialised) VAE. Inference calls are const, batched, and use the
// batch-norm running statistics whatever the training mode.
class VaeModel {
 public:
  explicit VaeModel(const VaeConfig& config, uint64_t init_seed = 0);
  VaeModel(VaeModel&&) = default;
  VaeModel& operator=(VaeModel&&) = default;

  const VaeConfig& config() const { return config_; }
  EnvKind env() const { return kind_; }
  int latent_dim() const { return config_.latent_dim; }
  int image_size() const { return envs::env_spec(kind_).image_size; }

  // Differentiable passes in the current mode (training: batch statistics, and the
  // running statistics are updated).
  Posterior encode(const nn::Var& images) const;  // [N, 3, H, W] in [0, 1]
  nn::Var decode(const nn::Var& z) const;         // -> [N, 3, H, W] in (0, 1)
  void set_training(bool on) const { net_.set_training(on); }

  // Inference (no graph, running statistics), in chunks of `chunk` images.
  nn::Tensor encode_mean(const nn::Tensor& images, int64_t chunk = 256) const;  // -> [N, latent]
  nn::Tensor decode(const nn::Tensor& latents, int64_t chunk = 256) const;      // -> [N,3,H,W]

  nn::Module& module() const { return net_; }
  int64_t parameter_count() const { return net_.parameter_count(); }

  // The weights and config in one checkpoint file (kind "vae").
  void save(const std::string& path) const;
  static VaeModel load(const std::string& path);

 private:
  void check_images(const nn::Shape& shape) const;

  VaeConfig config_;
  EnvKind kind_;
  mutable VaeNet net_;  // batch norm's mode and running statistics change under const use
};

struct VaeLosses {
  nn::Var total, recon, kl;  // scalars; recon = mean 0.5*SSE, kl = mean KL per image
};
// The beta-VAE loss of a batch with one reparameterised sample per image (current mode);
// `pixel_weights` ([N, 1, H, W], object_weights) weigh each pixel's squared error, null = 1.
VaeLosses vae_loss(const VaeModel& vae, const nn::Tensor& images, Rng& noise,
                   const nn::Tensor* pixel_weights = nullptr);

// Trains on the dataset's U_v (Adam), deterministic for options.seed, resumable.
VaeModel train_vae(const envs::Dataset& data, const VaeConfig& config, const TrainOptions& options);

}  // namespace gwrl::models
