// The AVAE baseline (Silva et al. 2020, after Yin et al. 2017; docs/design.md section 6):
// a vision VAE on raw images (the conv stack of vae.h) and an attribute VAE (MLP) trained
// jointly on paired data, each with its reconstruction and KL-to-prior terms, plus lambda
// times the symmetric KL between the two posteriors of a pair, which pulls them into one
// space.
// Policies use the posterior mean of the observed modality.
#pragma once

#include <cstdint>
#include <string>

#include "envs/dataset.h"
#include "models/gw.h"
#include "models/model_config.h"
#include "models/trainer_common.h"
#include "models/vae.h"

namespace gwrl::models {

// Simple Shapes: the class block and the continuous block each get their own input
// Linear (summed), then Linear-ReLU layers to hidden and to latent, then the mean and
// log-variance Linears. Decoder: latent -> hidden -> hidden (ReLU) -> [class log-softmax |
// tanh continuous]. Factory: the same without the split.
struct AttrEncoder : nn::Module {
  AttrEncoder() = default;
  AttrEncoder(const AttrLayout& layout, int hidden, int latent, Rng& rng);
  Posterior forward(const nn::Var& attrs) const;  // [N, attr_dim]
  void children(nn::ChildList& out) override;
  AttrLayout layout;
  nn::Linear in_class, in_continuous, hidden1, to_latent, to_mean, to_logvar;
};

struct AttrDecoder : nn::Module {
  AttrDecoder() = default;
  AttrDecoder(const AttrLayout& layout, int hidden, int latent, Rng& rng);
  nn::Var forward(const nn::Var& z) const;  // -> [N, attr_dim] as [log-probs | continuous]
  void children(nn::ChildList& out) override;
  AttrLayout layout;
  nn::Linear hidden0, hidden1, out_class, out_continuous;
};

struct AvaeNet : nn::Module {
  void children(nn::ChildList& out) override;
  ImageEncoder image_encoder;
  ImageDecoder image_decoder;
  AttrEncoder attr_encoder;
  AttrDecoder attr_decoder;
};

class AvaeModel {
 public:
  explicit AvaeModel(const AvaeConfig& config, uint64_t init_seed = 0);
  AvaeModel(AvaeModel&&) = default;
  AvaeModel& operator=(AvaeModel&&) = default;

  const AvaeConfig& config() const { return config_; }
  const AttrLayout& attr_layout() const { return layout_; }
  int latent_dim() const { return config_.latent_dim; }
  int image_size() const { return envs::env_spec(kind_).image_size; }

  // Differentiable, in the current mode. v takes images [N, 3, H, W] in [0, 1]; attr
  // takes attribute vectors [N, attr_dim].
  Posterior encode(Modality m, const nn::Var& x) const;
  // v -> images; attr -> [class log-probs | continuous] (the attribute loss's input).
  nn::Var decode_raw(Modality m, const nn::Var& z) const;
  void set_training(bool on) const { net_.set_training(on); }

  // Inference (no graph, running statistics): the posterior mean [N, latent], and decoding
  // (attr as an attribute vector with class probabilities).
  nn::Tensor encode_mean(Modality m, const nn::Tensor& x) const;
  nn::Tensor decode(Modality m, const nn::Tensor& z) const;

  nn::Module& module() const { return net_; }
  int64_t parameter_count() const { return net_.parameter_count(); }
  void save(const std::string& path) const;  // kind "avae"
  static AvaeModel load(const std::string& path);

 private:
  AvaeConfig config_;
  EnvKind kind_;
  AttrLayout layout_;
  mutable AvaeNet net_;  // batch norm's mode and running statistics change under const use
};

struct AvaeLosses {
  nn::Var total, recon_v, recon_attr, kl_v, kl_attr, cross_kl;  // scalars (batch means)
};
// recon_v: 0.5 * SSE per image; recon_attr: the GW's attribute loss (NLL + MSE) times
// attr_recon_weight; total = recon_v + recon_attr + beta (kl_v + kl_attr) + cross_kl * sym KL.
AvaeLosses avae_loss(const AvaeModel& m, const nn::Tensor& images, const nn::Tensor& attrs,
                     Rng& noise);

// Trains on the paired set M of the regime (training_sets in gw.h).
AvaeModel train_avae(const envs::Dataset& data, Regime regime, const AvaeConfig& config,
                     const TrainOptions& options);

}  // namespace gwrl::models
