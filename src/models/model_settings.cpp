// The model stages' settings tables and their translation (see model_settings.h). Defaults
// are sized to train in minutes on two cores (docs/results.md says why each was chosen);
// the paper's sizes are the `paper` presets.
#include "models/model_settings.h"

#include <cmath>
#include <type_traits>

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
       {"lr", kNumber, 1e-7, 1, 1e-3, {}, "Adam learning rate"}});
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

// One line per setting: its name and the config field it sets, for both directions.
template <class C, class Visit>
void vae_fields(C& c, Visit&& visit) {
  visit("width", c.width);
  visit("latent", c.latent_dim);
  visit("beta", c.beta);
  visit("steps", c.steps);
  visit("batch_size", c.batch_size);
  visit("lr", c.lr);
}

template <class C, class Visit>
void gw_fields(C& c, Visit&& visit) {
  visit("hidden", c.hidden);
  visit("layers", c.layers);
  visit("size", c.gw_dim);
  visit("steps", c.steps);
  visit("batch_size", c.batch_size);
  visit("lr", c.lr);
  visit("cycle_warmup", c.cycle_warmup);
}

template <class C, class Visit>
void avae_fields(C& c, Visit&& visit) {
  visit("width", c.width);
  visit("latent", c.latent_dim);
  visit("hidden", c.attr_hidden);
  visit("beta", c.beta);
  visit("lambda", c.cross_kl);
  visit("steps", c.steps);
  visit("batch_size", c.batch_size);
  visit("lr", c.lr);
}

auto reader(Settings& out) {
  return [&out](const char* name, const auto& field) { out[name] = double(field); };
}

auto writer(const Settings& s) {
  return [&s](const char* name, auto& field) {
    const auto it = s.find(name);
    if (it == s.end()) return;
    using Field = std::remove_reference_t<decltype(field)>;
    if constexpr (std::is_integral_v<Field>)
      field = Field(std::llround(it->second));
    else
      field = Field(it->second);
  };
}

const char* cycles_name(Regime r) { return r == Regime::kFull ? "cycles_full" : "cycles_low"; }

}  // namespace

Settings settings_of(const VaeConfig& c) {
  Settings s;
  vae_fields(c, reader(s));
  return s;
}

Settings settings_of(const GwConfig& c) {
  Settings s;
  gw_fields(c, reader(s));
  s["cosine_lr"] = c.lr_schedule == "cosine" ? 1 : 0;
  s[cycles_name(c.regime)] = c.coefficients.cycle;
  return s;
}

Settings settings_of(const AvaeConfig& c) {
  Settings s;
  avae_fields(c, reader(s));
  return s;
}

void apply_settings(VaeConfig& c, const Settings& s) { vae_fields(c, writer(s)); }

void apply_settings(GwConfig& c, const Settings& s) {
  gw_fields(c, writer(s));
  if (s.count("cosine_lr")) c.lr_schedule = std::llround(s.at("cosine_lr")) ? "cosine" : "constant";
  const auto cycles = s.find(cycles_name(c.regime));
  if (c.variant == GwVariant::kGw && cycles != s.end())
    c.coefficients.demi_cycle = c.coefficients.cycle = float(cycles->second);
}

void apply_settings(AvaeConfig& c, const Settings& s) { avae_fields(c, writer(s)); }

VaeConfig vae_config(const std::string& env, const Settings& s) {
  VaeConfig c;
  c.env = env;
  apply_settings(c, s);
  return c;
}

GwConfig gw_config(const std::string& env, GwVariant variant, Regime regime, const Settings& s) {
  GwConfig c;
  c.env = env;
  c.variant = variant;
  c.regime = regime;
  c.coefficients = paper_coefficients(env_kind(env), variant, regime);
  apply_settings(c, s);
  return c;
}

AvaeConfig avae_config(const std::string& env, const Settings& s) {
  AvaeConfig c;
  c.env = env;
  apply_settings(c, s);
  return c;
}

}  // namespace gwrl::models
