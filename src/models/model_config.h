// Configuration of the three trained representation models (beta-VAE, Global Workspace,
// AVAE): sizes, loss coefficients, optimiser settings, the `cpu` and `paper` presets, and
// JSON round-tripping that names the offending field. Numbers follow docs/design.md
// sections 4-6 and the paper's appendix ("Model Parameters", "GW losses details").
#pragma once

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "envs/env_spec.h"

namespace gwrl::models {

// The environment a model is for (its facts: envs/env_spec.h); the image VAEs have one
// architecture per environment.
using EnvKind = envs::EnvId;
EnvKind env_kind(const std::string& env_name);  // "simple-shapes" | "factory", else throws
std::string env_name(EnvKind kind);

// How an environment's normalised attribute vector is laid out: a one-hot class block
// (Simple Shapes: 3 classes) followed by continuous values in [-1, 1].
struct AttrLayout {
  int classes = 0;     // 3 for Simple Shapes, 0 for Factory
  int continuous = 0;  // 8 for Simple Shapes, 10 for Factory
  int dim() const { return classes + continuous; }
};
AttrLayout attr_layout(EnvKind kind);  // from the environment's spec

enum class GwVariant { kGw, kGwNoCycle, kClip };  // full GW, GW w/o cycles, CLIP-like
GwVariant gw_variant(const std::string& name);    // "gw" | "gw_nocycle" | "clip"
std::string gw_variant_name(GwVariant variant);

enum class Regime { kFull, kLow };
Regime regime(const std::string& name);  // "full" | "low"
std::string regime_name(Regime regime);

// L_GW = translation * L_tr + contrastive * L_cont + demi_cycle * L_dcy + cycle * L_cy
struct GwCoefficients {
  float translation{};  // alpha
  float contrastive{};  // beta
  float demi_cycle{};   // gamma
  float cycle{};        // theta
};
// The paper's table (docs/design.md section 5) for an environment, variant and regime.
GwCoefficients paper_coefficients(EnvKind kind, GwVariant variant, Regime regime);

// The configs hold no defaults of their own: every default is their settings table's
// (model_settings.h), and default_*_config(env) below builds a config from it. A config
// value-initialised here is all zeros, which validate() refuses.
struct VaeConfig {
  std::string env;
  int latent_dim{};
  int width{};   // channels of the last encoder conv; the layers have w/8, w/4, w/2, w
  float beta{};  // KL weight
  float lr{};
  int64_t batch_size{};
  int64_t steps{};
  // Weight of the reconstruction error where the environment's object shows (its share of
  // each pixel, Env::object_coverage); 1 = plain MSE. 1 here, so that a model file from
  // before the setting reads as what it was trained with.
  float object_weight = 1.0f;
};

struct GwConfig {
  std::string env;
  GwVariant variant{};
  Regime regime{};
  GwCoefficients coefficients;  // the paper's table for (env, variant, regime) by default
  int gw_dim{};
  int hidden{};               // width of every hidden layer of each encoder and decoder
  int layers{};               // hidden layers (Linear-ReLU) before the output Linear
  float contrastive_scale{};  // CLIP logit scale, fixed
  float lr{};
  std::string lr_schedule;  // "constant" or "cosine": annealed to 0 over `steps` (ours)
  // Fraction of `steps` over which the cycle coefficient ramps linearly from 0 to its value
  // (ours; 0 = the plain objective from the first step).
  float cycle_warmup{};
  int64_t batch_size{};  // each of the paired, U_v and U_attr batches
  int64_t steps{};
};

struct AvaeConfig {
  std::string env;
  int latent_dim{};
  int width{};                // vision VAE width, as VaeConfig::width
  int attr_hidden{};          // hidden width of the attribute VAE
  float beta{};               // KL(q || N(0, I)) weight of both VAEs (ours: as the beta-VAE)
  float cross_kl{};           // lambda on the symmetric KL between the two posteriors (ours)
  float attr_recon_weight{};  // ours: scales the attribute reconstruction term
  float lr{};
  int64_t batch_size{};
  int64_t steps{};
};

// Every setting of the config's table (model_settings.h) at its default for `env`: the
// `cpu` preset. The GW's coefficients are the paper's for (env, variant, regime) with the
// table's cycle weights.
VaeConfig default_vae_config(const std::string& env);
GwConfig default_gw_config(const std::string& env, GwVariant variant, Regime regime);
AvaeConfig default_avae_config(const std::string& env);

// Presets: "cpu" (the default, sized to train in minutes on two cores: the defaults of the
// settings tables, model_settings.h) and "paper".
std::vector<std::string> preset_names();
// Throws std::invalid_argument naming the known ones for an unknown preset or environment.
void check_preset(const std::string& env, const std::string& preset);
VaeConfig vae_preset(const std::string& env, const std::string& preset);
GwConfig gw_preset(const std::string& env, const std::string& preset, GwVariant variant,
                   Regime regime);
AvaeConfig avae_preset(const std::string& env, const std::string& preset);

// JSON (model_settings.cpp): to_json writes every field, under the names of the config's
// settings table (vae_config_settings(), ...); the *_from_json functions start from `base`
// and override the fields present, reading the names files written before took
// (latent_dim, gw_dim, attr_hidden, cross_kl, lr_schedule) as the current ones. Unknown
// fields, wrong types and out-of-range values throw SettingError (a std::invalid_argument)
// naming the JSON path under `path` ("gw config.hidden: must be in [1, 65536] (got -3)").
// A field that `j` and `base` both lack stays as `base` has it: a checkpoint read over a
// value-initialised config (zeros: the switches added later, cycle_warmup and cosine_lr,
// off as they were then) is refused by validate() if it lacks a field that needs a value.
nlohmann::json to_json(const VaeConfig& c);
nlohmann::json to_json(const GwConfig& c);
nlohmann::json to_json(const AvaeConfig& c);
VaeConfig vae_config_from_json(const nlohmann::json& j, VaeConfig base,
                               const std::string& path = "vae config");
GwConfig gw_config_from_json(const nlohmann::json& j, GwConfig base,
                             const std::string& path = "gw config");
AvaeConfig avae_config_from_json(const nlohmann::json& j, AvaeConfig base,
                                 const std::string& path = "avae config");
// Throws SettingError naming the bad field.
void validate(const VaeConfig& c, const std::string& path = "vae config");
void validate(const GwConfig& c, const std::string& path = "gw config");
void validate(const AvaeConfig& c, const std::string& path = "avae config");

// A model config (or a checkpoint's metadata holding one under "config") with the former
// field names replaced by the current ones, so checkpoints written before still load and
// resume.
nlohmann::json current_names(const nlohmann::json& j);

// Reads a JSON file (throws std::runtime_error with the path on I/O or parse errors).
nlohmann::json read_json_file(const std::string& path);
void write_json_file(const std::string& path, const nlohmann::json& j);

}  // namespace gwrl::models
