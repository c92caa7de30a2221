// Config validation names the offending field; defaults and presets are valid; the
// canonical form round-trips.
#include "experiment/config.h"

#include <gtest/gtest.h>

#include "experiment/presets.h"
#include "models/model_settings.h"
#include "rl/rl_settings.h"

using namespace gwrl::experiment;
using nlohmann::json;

namespace {

// The field and message of the error a config raises ("" if it is accepted).
std::string error_of(const json& j) {
  try {
    parse_config(j);
    return "";
  } catch (const ConfigError& e) {
    return e.what();
  }
}

json minimal() { return json{{"environments", {"simple-shapes"}}}; }

// A config that sets one setting of one environment's stage family.
json one_setting(const std::string& env, const std::string& family, const std::string& name,
                 const json& value) {
  return json{{"environments", {{env, {{family, {{name, value}}}}}}}};
}

}  // namespace

TEST(Config, MinimalConfigGetsDefaults) {
  auto c = parse_config(minimal());
  ASSERT_EQ(c.environments.size(), 1u);
  EXPECT_EQ(c.environments[0].name, "simple-shapes");
  EXPECT_EQ(c.regimes, (std::vector<std::string>{"full", "low"}));
  EXPECT_EQ(c.representations.size(), 6u);
  EXPECT_EQ(c.seeds.size(), 5u);
  EXPECT_DOUBLE_EQ(c.environments[0].low_paired_fraction(), 0.01);
  EXPECT_DOUBLE_EQ(c.environments[0].vae.at("beta"), 0.1);
  EXPECT_DOUBLE_EQ(c.environments[0].algorithm_params.at("ppo").at("n_steps"), 2048);
  auto f = parse_config(json{{"environments", {"factory"}}});
  EXPECT_DOUBLE_EQ(f.environments[0].low_paired_fraction(), 0.25);
  // Factory's defaults are the models' `cpu` preset (models/model_settings.cpp).
  EXPECT_DOUBLE_EQ(f.environments[0].gw.at("layers"), 3);
  EXPECT_DOUBLE_EQ(f.environments[0].vae.at("width"), 32);
}

// A setting has one default: a bare experiment config trains the models `gwrl train` trains
// with its `cpu` preset, and runs the policies with rl's SB3 defaults.
TEST(Config, DefaultsAreTheLibrariesDefaults) {
  for (const std::string env : {"simple-shapes", "factory"}) {
    SCOPED_TRACE(env);
    const auto c = parse_config(json{{"environments", {{env, {{"algorithms", {"ppo", "a2c"}}}}}}});
    const EnvConfig& e = c.env(env);
    EXPECT_EQ(gwrl::models::to_json(gwrl::models::vae_config(env, e.vae)),
              gwrl::models::to_json(gwrl::models::vae_preset(env, "cpu")));
    EXPECT_EQ(gwrl::models::to_json(gwrl::models::avae_config(env, e.avae)),
              gwrl::models::to_json(gwrl::models::avae_preset(env, "cpu")));
    for (const auto variant : {gwrl::models::GwVariant::kGw, gwrl::models::GwVariant::kClip})
      for (const auto regime : {gwrl::models::Regime::kFull, gwrl::models::Regime::kLow})
        EXPECT_EQ(gwrl::models::to_json(gwrl::models::gw_config(env, variant, regime, e.gw)),
                  gwrl::models::to_json(gwrl::models::gw_preset(env, "cpu", variant, regime)));
    EXPECT_EQ(gwrl::rl::algo_config_to_json(
                  gwrl::rl::algo_config(gwrl::rl::Algo::ppo, e.algorithm_params.at("ppo"))),
              gwrl::rl::algo_config_to_json(gwrl::rl::ppo_defaults()));
    EXPECT_EQ(gwrl::rl::algo_config_to_json(
                  gwrl::rl::algo_config(gwrl::rl::Algo::a2c, e.algorithm_params.at("a2c"))),
              gwrl::rl::algo_config_to_json(gwrl::rl::algo_preset("a2c")));
  }
}

TEST(Config, ErrorsNameTheField) {
  auto j = minimal();
  j["regimes"] = {"full", "mid"};
  EXPECT_EQ(error_of(j), "config.regimes[1]: must be one of full, low (got \"mid\")");

  j = minimal();
  j["colour"] = 1;
  EXPECT_EQ(error_of(j).rfind("config.colour: unknown field", 0), 0u) << error_of(j);

  j = one_setting("simple-shapes", "vae", "widht", 8);
  EXPECT_EQ(error_of(j).rfind("config.environments.simple-shapes.vae.widht: unknown field", 0), 0u)
      << error_of(j);

  j = one_setting("simple-shapes", "vae", "width", 3.5);
  EXPECT_EQ(error_of(j),
            "config.environments.simple-shapes.vae.width: must be an integer (got 3.5)");

  // Only an environment that maps its object's pixels takes a weighted VAE loss.
  j = one_setting("simple-shapes", "vae", "object_weight", 20);
  EXPECT_EQ(error_of(j),
            "config.environments.simple-shapes.vae.object_weight: must be 1: environment "
            "'simple-shapes' cannot tell where its object is");
  j = one_setting("factory", "vae", "object_weight", 20);
  EXPECT_EQ(error_of(j), "");
  // Only an environment whose object can leave the view takes items without it.
  j = one_setting("simple-shapes", "dataset", "out_of_view", 0.25);
  EXPECT_EQ(error_of(j),
            "config.environments.simple-shapes.dataset.out_of_view: must be 0: the object of "
            "environment 'simple-shapes' never leaves the view");
  j = one_setting("factory", "dataset", "out_of_view", 0.25);
  EXPECT_EQ(error_of(j), "");

  j = one_setting("simple-shapes", "ppo", "gamma", 2);
  EXPECT_EQ(error_of(j).rfind("config.environments.simple-shapes.ppo.gamma: must be in [0, 1]", 0),
            0u)
      << error_of(j);

  j = one_setting("simple-shapes", "a2c", "timesteps", 10);
  EXPECT_NE(error_of(j).find("config.environments.simple-shapes.a2c: settings for algorithm 'a2c'"),
            std::string::npos)
      << error_of(j);

  j = json{{"environments", {{"atari", json::object()}}}};
  EXPECT_EQ(
      error_of(j),
      "config.environments.atari: unknown environment 'atari' (expected simple-shapes, factory)");

  EXPECT_EQ(error_of(json::object()),
            "config.environments: missing (name at least one environment)");

  j = minimal();
  j["seeds"] = {0, 1, 1};
  EXPECT_EQ(error_of(j), "config.seeds[2]: 1 is listed twice");

  j = minimal();
  j["representations"] = {"gw", 3};
  EXPECT_EQ(
      error_of(j),
      "config.representations[1]: must be one of attr, v, gw, gw_nocycle, clip, avae (got 3)");

  j = minimal();
  j["train_modalities"] = json::array();
  EXPECT_EQ(error_of(j), "config.train_modalities: must be a non-empty list of attr, v (got [])");

  j = minimal();
  j["eval_episodes"] = "many";
  EXPECT_EQ(error_of(j), "config.eval_episodes: must be a number (got \"many\")");
}

TEST(Config, BadJsonTextIsAConfigError) {
  try {
    parse_config_json("{\"environments\": [");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field, "config");
    EXPECT_NE(e.message.find("not valid JSON"), std::string::npos);
  }
}

TEST(Config, CanonicalFormRoundTrips) {
  auto c = parse_config(preset_config("quick"));
  const std::string canon = c.canonical();
  EXPECT_EQ(parse_config(json::parse(canon)).canonical(), canon);
  // Writing a default explicitly does not change the canonical form.
  auto j = minimal();
  auto with_default = j;
  with_default["regimes"] = {"full", "low"};
  EXPECT_EQ(parse_config(j).canonical(), parse_config(with_default).canonical());
}

TEST(Config, EveryPresetIsValid) {
  for (const auto& name : preset_names()) {
    SCOPED_TRACE(name);
    auto c = parse_config(preset_config(name));
    EXPECT_EQ(c.name, name);
  }
  EXPECT_THROW(preset_config("huge"), std::invalid_argument);
  auto q = parse_config(preset_config("quick"));
  EXPECT_EQ(q.environments.size(), 1u);
  EXPECT_EQ(q.seeds.size(), 2u);
  EXPECT_EQ(q.representations.size(), 6u);
  auto s = parse_config(preset_config("standard"));
  EXPECT_EQ(s.environments.size(), 2u);
  EXPECT_EQ(s.seeds.size(), 5u);
  EXPECT_EQ(s.env("simple-shapes").algorithms, (std::vector<std::string>{"ppo", "a2c"}));
  auto p = parse_config(preset_config("paper"));
  EXPECT_DOUBLE_EQ(p.env("simple-shapes").dataset.at("size"), 500000);
  EXPECT_DOUBLE_EQ(p.env("factory").vae.at("width"), 1024);
  // The paper's pair count in the low regime (5 000 = 1%) in quick and standard too; the
  // paper preset keeps the paper's cycle weights, the others Simple Shapes' full-regime 5.
  EXPECT_DOUBLE_EQ(q.env("simple-shapes").dataset.at("size"), 500000);
  EXPECT_DOUBLE_EQ(s.env("simple-shapes").dataset.at("size"), 500000);
  EXPECT_DOUBLE_EQ(p.env("simple-shapes").gw.at("cycles_low"), 10);
  EXPECT_DOUBLE_EQ(p.env("factory").gw.at("cycles_low"), 5);
  EXPECT_DOUBLE_EQ(q.env("simple-shapes").gw.at("cycles_low"), 5);
}

// A preset is a set of overrides over the settings tables: it names a setting only where
// it differs from the table's default for that environment, so a default has one home.
TEST(Config, PresetsOnlyOverrideWhatDiffers) {
  for (const auto& name : preset_names()) {
    const json p = preset_config(name);
    for (const auto& [env, e] : p["environments"].items())
      for (const auto& family : families()) {
        if (!e.contains(family)) continue;
        const gwrl::SettingTable& table = family_settings(family);
        for (const auto& [setting, value] : e[family].items()) {
          const gwrl::Setting* s = table.find(setting);
          ASSERT_NE(s, nullptr) << name << " " << env << "." << family << "." << setting;
          EXPECT_NE(value.get<double>(), s->default_for(env))
              << name << " restates " << env << "." << family << "." << setting;
        }
      }
  }
}
