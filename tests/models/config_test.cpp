// Model configs: the paper's coefficient table per variant, presets, JSON round trips and
// errors that name the offending field.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "models/gw.h"
#include "models/model_config.h"
#include "models/model_settings.h"

namespace gwrl::models {
namespace {

void expect_coefficients(const GwCoefficients& k, float a, float b, float g, float t) {
  EXPECT_EQ(k.translation, a);
  EXPECT_EQ(k.contrastive, b);
  EXPECT_EQ(k.demi_cycle, g);
  EXPECT_EQ(k.cycle, t);
}

TEST(ModelConfig, PaperCoefficientTable) {
  const auto ss = EnvKind::kSimpleShapes, fac = EnvKind::kFactory;
  expect_coefficients(paper_coefficients(ss, GwVariant::kGw, Regime::kFull), 1, 0.1f, 5, 5);
  expect_coefficients(paper_coefficients(ss, GwVariant::kGw, Regime::kLow), 1, 0.1f, 10, 10);
  expect_coefficients(paper_coefficients(fac, GwVariant::kGw, Regime::kFull), 1, 0.1f, 1, 1);
  expect_coefficients(paper_coefficients(fac, GwVariant::kGw, Regime::kLow), 1, 0.1f, 5, 5);
  for (auto kind : {ss, fac})
    for (auto r : {Regime::kFull, Regime::kLow}) {
      expect_coefficients(paper_coefficients(kind, GwVariant::kGwNoCycle, r), 1, 0.1f, 0, 0);
      expect_coefficients(paper_coefficients(kind, GwVariant::kClip, r), 0, 1, 0, 0);
    }
}

TEST(ModelConfig, PresetsApplyTheTable) {
  for (const std::string preset : {"cpu", "paper"}) {
    const GwConfig c = gw_preset("simple-shapes", preset, GwVariant::kGw, Regime::kLow);
    // The cpu preset's one departure from the table: 5 on the cycles in Simple Shapes' low regime.
    const float cycles = preset == "cpu" ? 5 : 10;
    expect_coefficients(c.coefficients, 1, 0.1f, cycles, cycles);
    expect_coefficients(gw_preset("factory", preset, GwVariant::kGw, Regime::kLow).coefficients, 1,
                        0.1f, 5, 5);
    EXPECT_EQ(c.gw_dim, 12);
    const GwConfig clip = gw_preset("factory", preset, GwVariant::kClip, Regime::kFull);
    expect_coefficients(clip.coefficients, 0, 1, 0, 0);
  }
  const GwConfig paper_ss = gw_preset("simple-shapes", "paper", GwVariant::kGw, Regime::kFull);
  EXPECT_EQ(paper_ss.hidden, 128);
  EXPECT_EQ(paper_ss.layers, 3);
  const GwConfig paper_fac = gw_preset("factory", "paper", GwVariant::kGw, Regime::kFull);
  EXPECT_EQ(paper_fac.hidden, 512);
  EXPECT_EQ(paper_fac.layers, 5);
  EXPECT_EQ(vae_preset("simple-shapes", "paper").width, 1024);
  EXPECT_EQ(vae_preset("factory", "paper").latent_dim, 10);
  EXPECT_EQ(avae_preset("factory", "paper").latent_dim, 40);
  EXPECT_FLOAT_EQ(vae_preset("simple-shapes", "cpu").beta, 0.1f);
  EXPECT_THROW(vae_preset("simple-shapes", "huge"), std::invalid_argument);
  EXPECT_THROW(vae_preset("atari", "cpu"), std::invalid_argument);
}

TEST(ModelConfig, JsonRoundTrip) {
  GwConfig c = gw_preset("factory", "cpu", GwVariant::kGwNoCycle, Regime::kLow);
  c.hidden = 77;
  c.coefficients.cycle = 0.5f;
  const GwConfig back = gw_config_from_json(to_json(c), GwConfig{});
  EXPECT_EQ(to_json(back), to_json(c));
  VaeConfig v = vae_preset("simple-shapes", "cpu");
  v.width = 40;
  EXPECT_EQ(to_json(vae_config_from_json(to_json(v), VaeConfig{})), to_json(v));
  AvaeConfig a = avae_preset("simple-shapes", "cpu");
  a.cross_kl = 3;
  EXPECT_EQ(to_json(avae_config_from_json(to_json(a), AvaeConfig{})), to_json(a));
}

std::vector<std::string> keys(const nlohmann::json& j) {
  std::vector<std::string> out;
  for (auto it = j.begin(); it != j.end(); ++it) out.push_back(it.key());
  return out;
}

// to_json writes every field (a field left out would silently take its default when the
// config is read back by a later stage).
TEST(ModelConfig, JsonHasEveryField) {
  using V = std::vector<std::string>;
  EXPECT_EQ(keys(to_json(VaeConfig{})),
            (V{"batch_size", "beta", "env", "latent", "lr", "object_weight", "steps", "width"}));
  EXPECT_EQ(keys(to_json(AvaeConfig{})), (V{"attr_recon_weight", "batch_size", "beta", "env",
                                            "hidden", "lambda", "latent", "lr", "steps", "width"}));
  const auto gw = to_json(GwConfig{});
  EXPECT_EQ(keys(gw),
            (V{"batch_size", "coefficients", "contrastive_scale", "cosine_lr", "cycle_warmup",
               "env", "hidden", "layers", "lr", "regime", "size", "steps", "variant"}));
  EXPECT_EQ(keys(gw["coefficients"]), (V{"contrastive", "cycle", "demi_cycle", "translation"}));
  EXPECT_EQ(gw["variant"], "gw");
  EXPECT_EQ(gw["regime"], "full");
}

TEST(ModelConfig, PartialJsonOverridesOnlyGivenFields) {
  const GwConfig base = gw_preset("simple-shapes", "cpu", GwVariant::kGw, Regime::kFull);
  const GwConfig c = gw_config_from_json(nlohmann::json{{"steps", 12}}, base);
  EXPECT_EQ(c.steps, 12);
  EXPECT_EQ(c.hidden, base.hidden);
  EXPECT_EQ(c.coefficients.demi_cycle, base.coefficients.demi_cycle);
}

std::string error_of(const nlohmann::json& j) {
  try {
    gw_config_from_json(j, default_gw_config("simple-shapes", GwVariant::kGw, Regime::kFull));
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(ModelConfig, BadFieldsAreNamed) {
  EXPECT_EQ(error_of({{"hiden", 3}}).rfind("gw config.hiden: unknown field (expected one of", 0),
            0u);
  EXPECT_EQ(error_of({{"hidden", -3}}), "gw config.hidden: must be in [1, 65536] (got -3)");
  EXPECT_EQ(error_of({{"hidden", "wide"}}), "gw config.hidden: must be a number (got \"wide\")");
  EXPECT_NE(error_of({{"lr", 0}}).find("gw config.lr: must be in"), std::string::npos);
  EXPECT_EQ(error_of({{"variant", "gw2"}}),
            "gw config.variant: must be one of gw, gw_nocycle, clip (got \"gw2\")");
  EXPECT_NE(error_of({{"coefficients", {{"cycel", 1}}}}).find("gw config.coefficients.cycel:"),
            std::string::npos);
  EXPECT_EQ(error_of({{"coefficients", {{"cycle", -1}}}}),
            "gw config.coefficients.cycle: must be in [0, 1e+06] (got -1)");
  EXPECT_NE(error_of({{"env", "atari"}}).find("gw config.env: must be one of"), std::string::npos);
  EXPECT_NE(error_of({{"lr_schedule", "step"}}).find("gw config.lr_schedule: unknown field"),
            std::string::npos);
  EXPECT_EQ(error_of({{"cycle_warmup", 1.5}}),
            "gw config.cycle_warmup: must be in [0, 1] (got 1.5)");
  EXPECT_EQ(error_of({{"cosine_lr", 2}}), "gw config.cosine_lr: must be in [0, 1] (got 2)");
  EXPECT_EQ(error_of({{"batch_size", 1}}), "gw config.batch_size: must be >= 2 (got 1)");
  EXPECT_EQ(error_of({{"hidden", 3}}), "");
  // The rules beyond a range, in the same form.
  try {
    vae_config_from_json({{"width", 12}}, default_vae_config("simple-shapes"));
    ADD_FAILURE() << "width 12 accepted";
  } catch (const SettingError& e) {
    EXPECT_STREQ(e.what(), "vae config.width: must be a multiple of 8 (got 12)");
  }
}

// Every field of a model's JSON is a setting of its config table, and the reverse, so the
// table's reader sees each field (a field missing from either would be silently dropped).
TEST(ModelConfig, EveryFieldIsASetting) {
  auto check = [](const nlohmann::json& j, const SettingTable& t) {
    std::vector<std::string> names = t.names();
    std::sort(names.begin(), names.end());
    EXPECT_EQ(keys(j), names) << t.family();
  };
  check(to_json(VaeConfig{}), vae_config_settings());
  check(to_json(GwConfig{}), gw_config_settings());
  check(to_json(AvaeConfig{}), avae_config_settings());
}

// The configs have no defaults of their own: a built default is its table's, field by field,
// in every environment; a value-initialised one is refused.
TEST(ModelConfig, DefaultsAreTheTables) {
  for (const std::string env : {"simple-shapes", "factory"}) {
    SCOPED_TRACE(env);
    auto d = [&](const SettingTable& t, const char* name) {
      return t.find(name)->default_for(env);
    };
    const SettingTable &vt = vae_settings(), &gt = gw_settings(), &at = avae_settings();
    const VaeConfig v = default_vae_config(env);
    EXPECT_EQ(v.env, env);
    EXPECT_EQ(v.latent_dim, d(vt, "latent"));
    EXPECT_EQ(v.width, d(vt, "width"));
    EXPECT_FLOAT_EQ(v.beta, d(vt, "beta"));
    EXPECT_FLOAT_EQ(v.lr, d(vt, "lr"));
    EXPECT_EQ(v.batch_size, d(vt, "batch_size"));
    EXPECT_EQ(v.steps, d(vt, "steps"));
    for (const Regime r : {Regime::kFull, Regime::kLow}) {
      const GwConfig g = default_gw_config(env, GwVariant::kGw, r);
      EXPECT_EQ(g.env, env);
      EXPECT_EQ(g.variant, GwVariant::kGw);
      EXPECT_EQ(g.regime, r);
      EXPECT_EQ(g.gw_dim, d(gt, "size"));
      EXPECT_EQ(g.hidden, d(gt, "hidden"));
      EXPECT_EQ(g.layers, d(gt, "layers"));
      EXPECT_FLOAT_EQ(g.contrastive_scale,
                      gw_config_settings().find("contrastive_scale")->default_for(env));
      EXPECT_FLOAT_EQ(g.lr, d(gt, "lr"));
      EXPECT_EQ(g.lr_schedule, d(gt, "cosine_lr") == 1 ? "cosine" : "constant");
      EXPECT_FLOAT_EQ(g.cycle_warmup, d(gt, "cycle_warmup"));
      EXPECT_EQ(g.batch_size, d(gt, "batch_size"));
      EXPECT_EQ(g.steps, d(gt, "steps"));
      const float cycles = d(gt, r == Regime::kFull ? "cycles_full" : "cycles_low");
      const GwCoefficients paper = paper_coefficients(env_kind(env), GwVariant::kGw, r);
      expect_coefficients(g.coefficients, paper.translation, paper.contrastive, cycles, cycles);
    }
    const AvaeConfig a = default_avae_config(env);
    EXPECT_EQ(a.env, env);
    EXPECT_EQ(a.latent_dim, d(at, "latent"));
    EXPECT_EQ(a.width, d(at, "width"));
    EXPECT_EQ(a.attr_hidden, d(at, "hidden"));
    EXPECT_FLOAT_EQ(a.beta, d(at, "beta"));
    EXPECT_FLOAT_EQ(a.cross_kl, d(at, "lambda"));
    EXPECT_FLOAT_EQ(a.attr_recon_weight,
                    avae_config_settings().find("attr_recon_weight")->default_for(env));
    EXPECT_FLOAT_EQ(a.lr, d(at, "lr"));
    EXPECT_EQ(a.batch_size, d(at, "batch_size"));
    EXPECT_EQ(a.steps, d(at, "steps"));
    // The cpu preset is the defaults.
    EXPECT_EQ(to_json(vae_preset(env, "cpu")), to_json(v));
    EXPECT_EQ(to_json(avae_preset(env, "cpu")), to_json(a));
  }
  EXPECT_THROW(validate(VaeConfig{}), SettingError);
  EXPECT_THROW(validate(GwConfig{}), SettingError);
  EXPECT_THROW(validate(AvaeConfig{}), SettingError);
}

// The paper preset is the overrides of model_settings.cpp over the tables.
TEST(ModelConfig, PaperPresetIsOverridesOverTheTable) {
  const VaeConfig v = vae_preset("factory", "paper");
  EXPECT_EQ(v.width, 1024);
  EXPECT_EQ(v.batch_size, 64);
  EXPECT_EQ(v.steps, 100000);
  EXPECT_EQ(v.latent_dim, 10);  // the table's Factory default
  EXPECT_FLOAT_EQ(v.lr, 1e-3f);
  const AvaeConfig a = avae_preset("simple-shapes", "paper");
  EXPECT_EQ(a.attr_hidden, 128);
  EXPECT_EQ(a.batch_size, 64);
  EXPECT_EQ(preset_overrides("vae", "simple-shapes", "cpu"), nlohmann::json::object());
  EXPECT_THROW(preset_overrides("vae", "simple-shapes", "huge"), std::invalid_argument);
}

// Configs and checkpoints written before the fields took the settings tables' names read
// the same.
TEST(ModelConfig, FormerNamesStillRead) {
  const GwConfig gw =
      gw_config_from_json({{"gw_dim", 9}, {"lr_schedule", "constant"}},
                          default_gw_config("simple-shapes", GwVariant::kGw, Regime::kFull));
  EXPECT_EQ(gw.gw_dim, 9);
  EXPECT_EQ(gw.lr_schedule, "constant");
  EXPECT_EQ(vae_config_from_json({{"latent_dim", 7}}, default_vae_config("factory")).latent_dim, 7);
  const AvaeConfig a = avae_config_from_json({{"attr_hidden", 33}, {"cross_kl", 2}},
                                             default_avae_config("simple-shapes"));
  EXPECT_EQ(a.attr_hidden, 33);
  EXPECT_EQ(a.cross_kl, 2);
}

// The cycle warm-up ramps only the cycle coefficient, linearly, and only over its fraction.
// A VAE file written before object_weight existed reads as plain MSE.
TEST(ModelConfig, AVaeConfigWithoutObjectWeightIsPlainMse) {
  nlohmann::json j = to_json(vae_preset("factory", "cpu"));
  j.erase("object_weight");
  EXPECT_EQ(vae_config_from_json(j, VaeConfig{}).object_weight, 1.0f);
  VaeConfig weighted = vae_preset("factory", "cpu");
  weighted.object_weight = 20;
  EXPECT_EQ(vae_config_from_json(to_json(weighted), VaeConfig{}).object_weight, 20.0f);
}

TEST(ModelConfig, CycleWarmupRampsTheCycleTerm) {
  GwConfig c = gw_preset("simple-shapes", "cpu", GwVariant::kGw, Regime::kFull);
  c.steps = 1000;
  c.cycle_warmup = 0.5f;
  expect_coefficients(coefficients_at(c, 0), 1, 0.1f, 5, 0);
  expect_coefficients(coefficients_at(c, 250), 1, 0.1f, 5, 2.5f);
  expect_coefficients(coefficients_at(c, 500), 1, 0.1f, 5, 5);
  expect_coefficients(coefficients_at(c, 999), 1, 0.1f, 5, 5);
  c.cycle_warmup = 0;
  expect_coefficients(coefficients_at(c, 0), 1, 0.1f, 5, 5);
  // The paper preset keeps the plain objective and a constant rate.
  const GwConfig paper = gw_preset("simple-shapes", "paper", GwVariant::kGw, Regime::kFull);
  EXPECT_EQ(paper.cycle_warmup, 0.0f);
  EXPECT_EQ(paper.lr_schedule, "constant");
}

}  // namespace
}  // namespace gwrl::models
