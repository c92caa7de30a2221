// The model stages' settings tables, the models' JSON configs read and written through them,
// and the presets (see model_settings.h). Defaults are sized to train in minutes on two cores
// (docs/results.md says why each was chosen); the paper's sizes are the `paper` overrides.
#include "models/model_settings.h"

#include <algorithm>
#include <cmath>

#include "envs/env_spec.h"
#include "util/config_reader.h"

namespace gwrl::models {
namespace {

using T = Setting::Type;
constexpr T kInt = T::kInt, kNumber = T::kNumber;

}  // namespace

const SettingTable& vae_settings() {
  static const SettingTable t(
      "vae",
      {{"width",
        kInt,
        4,
        4096,
        64,
        {{"factory", 32}},
        "channels of the last encoder convolution (paper: 1024); the layers have w/8, w/4, w/2, w"},
       {"latent", kInt, 1, 512, 12, {{"factory", 10}}, "latent dimensions"},
       {"beta", kNumber, 0, 100, 0.1, {}, "weight of the KL term"},
       // Simple Shapes: width 64 is the narrowest that encodes shape and orientation; the
       // reconstruction error plateaus after about 6000 steps (docs/results.md, "The VAE:
       // which width encodes what").
       {"steps", kInt, 1, 1e8, 6000, {{"factory", 2000}}, "optimisation steps"},
       {"batch_size", kInt, 1, 65536, 64, {{"factory", 32}}, "images per step"},
       {"lr", kNumber, 1e-7, 1, 1e-3, {}, "Adam learning rate"},
       Setting{"object_weight",
               kNumber,
               1,
               1000,
               1,
               {},
               "weight of the reconstruction error on the pixels showing the object (Factory: "
               "the table); 1 = plain MSE"}
           .added_later()});
  return t;
}

const SettingTable& gw_settings() {
  static const SettingTable t(
      "gw", {{"hidden",
              kInt,
              1,
              65536,
              128,
              {{"factory", 256}},
              "width of every hidden layer of the encoders and decoders"},
             {"layers", kInt, 1, 64, 3, {}, "hidden layers of each encoder and decoder"},
             {"size", kInt, 1, 4096, 12, {}, "dimensions of the workspace"},
             {"steps", kInt, 1, 1e8, 20000, {{"factory", 3000}}, "optimisation steps"},
             {"batch_size",
              kInt,
              1,
              65536,
              256,
              {},
              "items per step, of each of the paired and unpaired batches"},
             // The cycle term, on from the first step, holds the translation back (a constant
             // 1e-3: class accuracy 0.79 and rotation error 81 deg at 10 000 steps, 50 deg at
             // 30 000). Ramped in over the first half with a cosine-annealed 3e-3, 20 000 steps
             // reach 0.996 and 10 deg (docs/results.md, "Why the full GW lagged").
             {"lr", kNumber, 1e-7, 1, 3e-3, {}, "Adam learning rate"},
             {"cosine_lr",
              kInt,
              0,
              1,
              1,
              {},
              "1: the learning rate is annealed to 0 (cosine); 0: constant"},
             {"cycle_warmup",
              kNumber,
              0,
              1,
              0.5,
              {},
              "fraction of the steps over which the cycle weights ramp up from 0"},
             // The paper's weights, but 5 instead of 10 in Simple Shapes' low regime: with this
             // schedule the paper's 10 on both cycle terms lets the cycles settle on a code of
             // their own, and the image side never reads the rotation (5 000 pairs: 70.9 deg, GW
             // w/o cycles 31.0); the full regime's 5 reads it at 13-15 deg over two seeds
             // (docs/results.md, "the low regime, 5 000 pairs"). The `paper` presets set 10.
             {"cycles_full",
              kNumber,
              0,
              1e6,
              5,
              {{"factory", 1}},
              "demi-cycle and cycle weight of the full GW, full regime"},
             {"cycles_low",
              kNumber,
              0,
              1e6,
              5,
              {},
              "demi-cycle and cycle weight of the full GW, low regime"}});
  return t;
}

const SettingTable& avae_settings() {
  static const SettingTable t(
      "avae",
      {{"width", kInt, 4, 4096, 64, {{"factory", 32}}, "vision VAE width, as the VAE's"},
       {"latent", kInt, 1, 512, 12, {{"factory", 40}}, "latent dimensions"},
       {"hidden", kInt, 1, 65536, 128, {{"factory", 256}}, "hidden width of the attribute VAE"},
       {"beta", kNumber, 0, 100, 0.1, {}, "weight of each VAE's KL term"},
       {"lambda", kNumber, 0, 1e6, 1, {}, "weight of the symmetric KL between the two posteriors"},
       {"steps", kInt, 1, 1e8, 4000, {{"factory", 2000}}, "optimisation steps"},
       {"batch_size", kInt, 1, 65536, 64, {{"factory", 32}}, "paired items per step"},
       {"lr", kNumber, 1e-7, 1, 1e-3, {}, "Adam learning rate"}});
  return t;
}

namespace {

using nlohmann::json;

Setting env_setting() {
  std::vector<std::string> names;
  for (const auto& s : envs::env_specs()) names.push_back(s.name);
  return Setting::choice("env", names, "simple-shapes", "environment the model is for");
}

// `table`'s settings but `except`, after `first`.
std::vector<Setting> config_settings(std::vector<Setting> first, const SettingTable& table,
                                     const std::vector<std::string>& except = {}) {
  for (const auto& s : table.settings())
    if (std::find(except.begin(), except.end(), s.name) == except.end()) first.push_back(s);
  return first;
}

const SettingTable& coefficient_settings() {
  static const SettingTable t(
      "coefficients",
      {{"translation", kNumber, 0, 1e6, 1, {}, "alpha, weight of the translation loss"},
       {"contrastive", kNumber, 0, 1e6, 0.1, {}, "beta, weight of the contrastive loss"},
       {"demi_cycle", kNumber, 0, 1e6, 0, {}, "gamma, weight of the demi-cycle loss"},
       {"cycle", kNumber, 0, 1e6, 0, {}, "theta, weight of the cycle loss"}});
  return t;
}

}  // namespace

const SettingTable& vae_config_settings() {
  static const SettingTable t("vae config", config_settings({env_setting()}, vae_settings()));
  return t;
}

const SettingTable& gw_config_settings() {
  static const SettingTable t(
      "gw config",
      config_settings(
          {env_setting(),
           Setting::choice("variant", {"gw", "gw_nocycle", "clip"}, "gw",
                           "full GW, GW without cycles, or CLIP-like"),
           Setting::choice("regime", {"full", "low"}, "full",
                           "data regime: all items paired, or few"),
           Setting::nested("coefficients", coefficient_settings(),
                           "loss weights; the paper's for (env, variant, regime) by default"),
           {"contrastive_scale", kNumber, 1e-3, 1e4, 1 / 0.07, {}, "CLIP logit scale, fixed"}},
          gw_settings(), {"cycles_full", "cycles_low"}));
  return t;
}

const SettingTable& avae_config_settings() {
  static const SettingTable t(
      "avae config",
      config_settings(
          {env_setting(),
           {"attr_recon_weight", kNumber, 0, 1e6, 1, {}, "scales the attribute reconstruction"}},
          avae_settings()));
  return t;
}

json preset_overrides(const std::string& family, const std::string& env,
                      const std::string& preset) {
  check_preset(env, preset);
  const bool shapes = env_kind(env) == EnvKind::kSimpleShapes;
  if (family != "vae" && family != "gw" && family != "avae")
    throw std::invalid_argument("unknown model family '" + family + "'");
  if (preset == "cpu") return json::object();
  // The paper's appendix ("Model Parameters"): VAE width 1024, batches of 64 and 2056,
  // 100 000 steps at a constant 1e-3, the paper's cycle weights (docs/design.md section 5).
  json o = {{"steps", 100000}};
  if (family == "gw") {
    o.update({{"batch_size", 2056}, {"lr", 1e-3}, {"cosine_lr", 0}, {"cycle_warmup", 0}});
    if (shapes)  // hidden 128, 3 layers: the defaults
      o["cycles_low"] = 10;
    else
      o.update({{"hidden", 512}, {"layers", 5}});
    return o;
  }
  o["width"] = 1024;
  if (!shapes) o["batch_size"] = 64;  // Simple Shapes' default
  if (family == "avae" && !shapes) o["hidden"] = 512;
  return o;
}

// ---- The models' JSON configs: each field bound to its setting once. ----

namespace {

// Each config's plain fields by setting name, for to_json and the readers. `C` is the
// config or a const one.
template <class C, class Visit>
void vae_fields(C& c, Visit&& visit) {
  visit("env", c.env);
  visit("latent", c.latent_dim);
  visit("width", c.width);
  visit("beta", c.beta);
  visit("lr", c.lr);
  visit("batch_size", c.batch_size);
  visit("steps", c.steps);
  visit("object_weight", c.object_weight);
}

template <class C, class Visit>
void gw_fields(C& c, Visit&& visit) {
  visit("env", c.env);
  visit("size", c.gw_dim);
  visit("hidden", c.hidden);
  visit("layers", c.layers);
  visit("contrastive_scale", c.contrastive_scale);
  visit("lr", c.lr);
  visit("cycle_warmup", c.cycle_warmup);
  visit("batch_size", c.batch_size);
  visit("steps", c.steps);
}

template <class C, class Visit>
void coefficient_fields(C& k, Visit&& visit) {
  visit("translation", k.translation);
  visit("contrastive", k.contrastive);
  visit("demi_cycle", k.demi_cycle);
  visit("cycle", k.cycle);
}

template <class C, class Visit>
void avae_fields(C& c, Visit&& visit) {
  visit("env", c.env);
  visit("latent", c.latent_dim);
  visit("width", c.width);
  visit("hidden", c.attr_hidden);
  visit("beta", c.beta);
  visit("lambda", c.cross_kl);
  visit("attr_recon_weight", c.attr_recon_weight);
  visit("lr", c.lr);
  visit("batch_size", c.batch_size);
  visit("steps", c.steps);
}

// The rules beyond a setting's range, as the table words its errors.
void require(bool ok, const std::string& path, const std::string& name,
             const std::string& message) {
  if (!ok) throw SettingError(field_path(path, name), message);
}

template <class Config>
void check_image_vae(const Config& c, const std::string& path) {
  require(c.width % 8 == 0, path, "width",
          "must be a multiple of 8 (got " + std::to_string(c.width) + ")");
  require(c.batch_size >= 2, path, "batch_size",
          "must be >= 2, for the batch norm (got " + std::to_string(c.batch_size) + ")");
}

}  // namespace

json to_json(const VaeConfig& c) {
  json j = json::object();
  vae_fields(c, json_writer(j));
  return j;
}

json to_json(const GwConfig& c) {
  json coefficients = json::object();
  coefficient_fields(c.coefficients, json_writer(coefficients));
  json j = {{"variant", gw_variant_name(c.variant)},
            {"regime", regime_name(c.regime)},
            {"coefficients", coefficients},
            {"cosine_lr", c.lr_schedule == "cosine" ? 1 : 0}};
  gw_fields(c, json_writer(j));
  return j;
}

json to_json(const AvaeConfig& c) {
  json j = json::object();
  avae_fields(c, json_writer(j));
  return j;
}

namespace {

// Each config's reader: its table, its fields and the rules that join them.
const ConfigReader<VaeConfig> vae_reader = {
    vae_config_settings, [](const VaeConfig& c) { return to_json(c); },
    [](const json& v, VaeConfig& c) { vae_fields(c, json_reader(v)); }, check_image_vae<VaeConfig>,
    current_names};

const ConfigReader<GwConfig> gw_reader = {
    gw_config_settings, [](const GwConfig& c) { return to_json(c); },
    [](const json& v, GwConfig& c) {
      gw_fields(c, json_reader(v));
      coefficient_fields(c.coefficients, json_reader(v.at("coefficients")));
      c.variant = gw_variant(v.at("variant"));
      c.regime = regime(v.at("regime"));
      c.lr_schedule = v.at("cosine_lr") == 1 ? "cosine" : "constant";
    },
    [](const GwConfig& c, const std::string& path) {
      require(c.lr_schedule == "constant" || c.lr_schedule == "cosine", path, "lr_schedule",
              "must be constant or cosine (got " + c.lr_schedule + ")");
      require(c.batch_size >= 2, path, "batch_size",
              "must be >= 2 (got " + std::to_string(c.batch_size) + ")");
    },
    current_names};

const ConfigReader<AvaeConfig> avae_reader = {
    avae_config_settings, [](const AvaeConfig& c) { return to_json(c); },
    [](const json& v, AvaeConfig& c) { avae_fields(c, json_reader(v)); },
    check_image_vae<AvaeConfig>, current_names};

}  // namespace

void validate(const VaeConfig& c, const std::string& path) { vae_reader.validate(c, path); }
void validate(const GwConfig& c, const std::string& path) { gw_reader.validate(c, path); }
void validate(const AvaeConfig& c, const std::string& path) { avae_reader.validate(c, path); }

VaeConfig vae_config_from_json(const json& j, VaeConfig c, const std::string& path) {
  return vae_reader.from_json(j, std::move(c), path);
}

GwConfig gw_config_from_json(const json& j, GwConfig c, const std::string& path) {
  return gw_reader.from_json(j, std::move(c), path);
}

AvaeConfig avae_config_from_json(const json& j, AvaeConfig c, const std::string& path) {
  return avae_reader.from_json(j, std::move(c), path);
}

// ---- From a stage's settings ----

namespace {

// The config table's defaults for `env` with a stage's settings `s` over them (those of
// its names that are config fields: the GW's cycles_* are not).
json config_json(const SettingTable& config_table, const std::string& env, const Settings& s) {
  json j = config_table.defaults_json(env);
  j["env"] = env;
  const json given = settings_json(s);
  for (const auto& [name, value] : given.items())
    if (j.contains(name)) j[name] = value;
  return j;
}

}  // namespace

VaeConfig vae_config(const std::string& env, const Settings& s) {
  return vae_config_from_json(config_json(vae_config_settings(), env, s), VaeConfig{});
}

GwConfig gw_config(const std::string& env, GwVariant variant, Regime regime, const Settings& s) {
  json j = config_json(gw_config_settings(), env, s);
  j["variant"] = gw_variant_name(variant);
  j["regime"] = regime_name(regime);
  GwCoefficients k = paper_coefficients(env_kind(env), variant, regime);
  const auto cycles = s.find(regime == Regime::kFull ? "cycles_full" : "cycles_low");
  if (variant == GwVariant::kGw && cycles != s.end())
    k.demi_cycle = k.cycle = float(cycles->second);
  coefficient_fields(k, json_writer(j["coefficients"]));
  return gw_config_from_json(j, GwConfig{});
}

AvaeConfig avae_config(const std::string& env, const Settings& s) {
  return avae_config_from_json(config_json(avae_config_settings(), env, s), AvaeConfig{});
}

VaeConfig default_vae_config(const std::string& env) {
  return vae_config(env, vae_settings().defaults(env));
}

GwConfig default_gw_config(const std::string& env, GwVariant variant, Regime regime) {
  return gw_config(env, variant, regime, gw_settings().defaults(env));
}

AvaeConfig default_avae_config(const std::string& env) {
  return avae_config(env, avae_settings().defaults(env));
}

}  // namespace gwrl::models
