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
// "v" for "attr" and "attr" for "v"; throws std::invalid_argument for anything else.
std::string other_modality(const std::string& modality);
// The representation a policy trained on `trained` acts through from `modality`: the same
// model's encoding of that modality (gw_attr from v: gw_v); a unimodal policy only from its
// own modality (throws std::invalid_argument otherwise).
std::string acting_repr(const std::string& trained, const std::string& modality);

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

// The models behind one representation's encoders (the VAE, and for gw*/clip the GW on its
// latents; or the AVAE), loaded once and shared by the encoders of both modalities.
struct LoadedModels;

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
  // The models this encoder runs (null for attr): encoders built from one load_models()
  // share them.
  virtual const LoadedModels* models() const { return nullptr; }

  // The cross-modal translations of the multimodal model behind this encoder, run on the
  // models it already holds (the dashboard's reconstructions). Unimodal encoders have none
  // and throw std::logic_error.
  virtual bool translates() const { return false; }
  // attributes [N, attr_dim] -> images [N, 3, H, W] in (0, 1)
  virtual nn::Tensor image_from_attr(const nn::Tensor& attr) const;
  // images [N, 3, H, W] in [0, 1] -> attributes [N, attr_dim]
  virtual nn::Tensor attr_from_image(const nn::Tensor& images) const;
};

// Loads the models the representation `repr` needs for `env`, for the encoders of either
// modality (none for attr). Throws std::invalid_argument for an unknown name,
// std::runtime_error for a model file that is missing or belongs to another env or model.
std::shared_ptr<const LoadedModels> load_models(const std::string& repr, const envs::Env& env,
                                                const ModelPaths& paths);
// The encoder of `repr` on models load_models() loaded for `repr` or for the other modality
// of the same model (throws std::invalid_argument for models of another representation).
std::unique_ptr<ObservationEncoder> make_observation_encoder_on(
    const std::string& repr, const envs::Env& env, std::shared_ptr<const LoadedModels> models);
// Loads the models and builds the encoder of `repr` on them.
std::unique_ptr<ObservationEncoder> make_observation_encoder(const std::string& repr,
                                                             const envs::Env& env,
                                                             const ModelPaths& models);

}  // namespace gwrl::rl
