// The Global Workspace (docs/design.md section 5; Devillers et al. 2023 as used by the paper): per
// modality an MLP encoder into the 12-d GW state (tanh) and an MLP decoder back to that
// modality's unimodal latent. v's latent is the VAE posterior mean; attr's "latent" is the
// normalised attribute vector itself, and its decoder ends in a class log-softmax (Simple
// Shapes) plus tanh for the continuous values.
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

enum class Modality { kV, kAttr };
Modality modality(const std::string& name);  // "v" | "attr"
std::string modality_name(Modality m);

// Encoders e_v, e_attr and decoders d_v, d_attr: [Linear-ReLU] x layers, then a Linear.
struct GwNet : nn::Module {
  void children(nn::ChildList& out) override;
  nn::Mlp encoder_v, encoder_attr, decoder_v, decoder_attr;
};

class GwModel {
 public:
  // v_dim: the VAE latent size; the attribute size comes from the environment.
  GwModel(const GwConfig& config, int v_dim, uint64_t init_seed = 0);
  GwModel(GwModel&&) = default;
  GwModel& operator=(GwModel&&) = default;

  const GwConfig& config() const { return config_; }
  const AttrLayout& attr_layout() const { return layout_; }
  int v_dim() const { return v_dim_; }
  int attr_dim() const { return layout_.dim(); }
  int gw_dim() const { return config_.gw_dim; }
  int input_dim(Modality m) const { return m == Modality::kV ? v_dim_ : attr_dim(); }

  // Differentiable. encode: [N, input_dim(m)] -> tanh GW state [N, gw_dim].
  nn::Var encode(Modality m, const nn::Var& x) const;
  // decode_raw: GW state -> v: [N, v_dim] latent; attr: [N, attr_dim] as
  // [class log-probabilities | tanh continuous values] (what the losses compare).
  nn::Var decode_raw(Modality m, const nn::Var& z) const;
  // decode: like decode_raw, but attr comes back as an attribute vector (class
  // probabilities in place of log-probabilities), fit to be encoded again (cycles).
  nn::Var decode(Modality m, const nn::Var& z) const;

  // Inference (no graph). Any batch size, including 1.
  nn::Tensor encode(Modality m, const nn::Tensor& x) const;  // -> [N, gw_dim]
  nn::Tensor decode(Modality m, const nn::Tensor& z) const;  // -> [N, input_dim(m)]
  // From one modality's input to the other's through the GW: decode(to, encode(from, x)).
  nn::Tensor translate(Modality from, Modality to, const nn::Tensor& x) const;

  nn::Module& module() const { return net_; }
  int64_t parameter_count() const { return net_.parameter_count(); }

  void save(const std::string& path) const;  // kind "gw", meta holds config and v_dim
  static GwModel load(const std::string& path);

 private:
  void check_input(Modality m, const nn::Var& x, const char* what) const;

  GwConfig config_;
  AttrLayout layout_;
  int v_dim_;
  mutable GwNet net_;  // const access for optimisers and checkpoints
};

// The training sets of a regime: full uses every training item as paired; low keeps U_v
// and U_attr whole and pairs the environment's EnvSpec::low_paired_fraction of them (the
// dataset's own M when it was generated with that fraction, else the same seeded
// construction).
struct TrainingSets {
  std::vector<int64_t> paired, u_v, u_attr;
};
TrainingSets training_sets(const envs::Dataset& data, Regime regime);

// The loss coefficients used at training step `step`: the config's, with the cycle term
// scaled by the warm-up ramp (config.cycle_warmup).
GwCoefficients coefficients_at(const GwConfig& config, int64_t step);

// Trains a GW on unimodal latents: `v_latents` [data.size(), v_dim] holds the frozen VAE
// posterior mean of every dataset item (see latents.h), attributes come from the dataset.
// Each step draws one batch from M, one from U_v and one from U_attr.
GwModel train_gw(const nn::Tensor& v_latents, const envs::Dataset& data, const GwConfig& config,
                 const TrainOptions& options);

}  // namespace gwrl::models
