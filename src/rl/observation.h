// Representation adapters: turn a batch of environment observations into the feature
// vectors a policy sees. `attr` is the normalised attribute vector itself; `v` the
// beta-VAE posterior mean of the rendered image; `M_attr` / `M_v` (M in gw, gw_nocycle,
// clip, avae) a multimodal model's encoding of the attributes or of the image (paper,
// section "Policy training"). A policy trained on M_x can be evaluated on M_y unchanged.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "envs/env.h"
#include "nn/tensor.h"

namespace gwrl::rl {

// What a representation name means.
struct ReprSpec {
  std::string name;      // "attr", "v", "gw_attr", ...
  std::string model;     // "" for attr, "vae" for v, else gw | gw_nocycle | clip | avae
  std::string modality;  // "attr" | "v"
  bool needs_image() const { return modality == "v"; }
  bool unimodal() const { return model.empty() || model == "vae"; }
};
ReprSpec parse_repr(const std::string& name);  // throws std::invalid_argument
std::vector<std::string> repr_names();
// Whether a policy trained on `trained` may be evaluated on `evaluated`: the same name,
// or the two modalities of one multimodal model.
bool same_representation_space(const ReprSpec& trained, const ReprSpec& evaluated);

// Model files an encoder loads (a file, or the directory `gwrl train vae|gw|avae --out`
// wrote, holding vae.gwck / gw.gwck / avae.gwck); the ones a representation does not use
// are ignored.
struct ModelPaths {
  std::string vae;    // the image beta-VAE (v, and gw*/clip: the GW's inputs are its latents)
  std::string model;  // the multimodal model (gw, gw_nocycle, clip, avae)
  // Benchmarks only: with no file given, use freshly initialised models of the `cpu`
  // preset size (encoding cost does not depend on the weights). Never for real runs.
  bool allow_untrained = false;
};

class ObservationEncoder {
 public:
  virtual ~ObservationEncoder() = default;
  virtual const ReprSpec& spec() const = 0;
  virtual int dim() const = 0;
  bool needs_image() const { return spec().needs_image(); }
  // Encodes n observations into out [n, dim()]; images must be rendered if needs_image().
  virtual void encode(const envs::Observation* const* obs, int n, float* out) = 0;
  // The model files used, recorded in policy checkpoints.
  virtual ModelPaths model_paths() const { return {}; }

  // The cross-modal translations of the multimodal model behind this encoder, run on the
  // models it already holds (the dashboard's reconstructions). Unimodal encoders have none
  // and throw std::logic_error.
  virtual bool translates() const { return false; }
  // attributes [N, attr_dim] -> images [N, 3, H, W] in (0, 1)
  virtual nn::Tensor image_from_attr(const nn::Tensor& attr) const;
  // images [N, 3, H, W] in [0, 1] -> attributes [N, attr_dim]
  virtual nn::Tensor attr_from_image(const nn::Tensor& images) const;
};

// Builds the encoder of `repr` for `env` (throws std::invalid_argument for an unknown
// name, std::runtime_error for a model file that is missing or belongs to another env).
std::unique_ptr<ObservationEncoder> make_observation_encoder(const std::string& repr,
                                                             const envs::Env& env,
                                                             const ModelPaths& models);

}  // namespace gwrl::rl
