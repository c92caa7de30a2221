// The launch form's mapping onto pipeline configs: every preset's form values, overrides
// applied to every environment, field paths of errors mapped back to form fields.
#include "server/launch_form.h"

#include <gtest/gtest.h>

#include "experiment/config.h"
#include "experiment/presets.h"
#include "server/api_backend.h"

namespace gwrl::server {
namespace {

// Which form field a launch request's error names ("api:..." when build_config refuses it,
// "config:..." when the config's validator does), or "accepted".
std::string refused_field(const json& request) {
  try {
    experiment::parse_config(build_config(request));
  } catch (const ApiError& e) {
    return "api:" + e.field;
  } catch (const experiment::ConfigError& e) {
    return "config:" + form_field(e.field, request);
  }
  return "accepted";
}

TEST(LaunchForm, OptionsCoverEveryPresetAndField) {
  const json options = launch_form_options();
  ASSERT_EQ(options["presets"].size(), experiment::preset_names().size());
  for (const auto& preset : options["presets"]) {
    // Submitting a preset's own form values unchanged gives back exactly that preset.
    json request = {{"preset", preset["name"]}, {"config", preset["config"]}};
    const json config = build_config(request);
    const auto canonical = experiment::parse_config(config).to_json();
    EXPECT_EQ(matching_preset(canonical), preset["name"].get<std::string>()) << preset["name"];
    for (const auto& number : options["numbers"]) {
      const std::string key = number["key"];
      const auto dot = key.find('.');
      const json v = dot == std::string::npos
                         ? preset["config"][key]
                         : preset["config"][key.substr(0, dot)][key.substr(dot + 1)];
      EXPECT_TRUE(v.is_number()) << preset["name"] << " " << key;
    }
  }
}

// /api/options carries what the dashboard shows of the libraries: each environment's facts
// (envs::EnvSpec) and every settings table, with the ranges the form fields use.
TEST(LaunchForm, OptionsCarryEnvironmentFactsAndSettingsTables) {
  const json options = launch_form_options();
  ASSERT_EQ(options["environments"].size(), 2u);
  const json& factory = options["environments"][1];
  EXPECT_EQ(factory["id"], "factory");
  EXPECT_EQ(factory["label"], "Factory");
  EXPECT_EQ(factory["image_size"], 128);
  EXPECT_EQ(factory["attributes"].size(), 10u);
  EXPECT_EQ(factory["low_paired_fraction"], 0.25);
  for (const auto& family : experiment::families())
    EXPECT_TRUE(options["settings"].contains(family)) << family;
  const json& width = options["settings"]["vae"][0];
  EXPECT_EQ(width["name"], "width");
  EXPECT_EQ(width["defaults"]["factory"], 32);
  // The form's own numbers (seeds, evaluation episodes) have a table too.
  // So has the robustness block (its grids' ranges).
  const json& robustness = options["settings"]["robustness"];
  ASSERT_EQ(robustness.size(), 4u);
  EXPECT_EQ(robustness[2]["name"], "flicker");
  EXPECT_EQ(robustness[2]["max"], 1);
  const json& seeds = options["settings"]["experiment"][1];
  EXPECT_EQ(seeds["name"], "seeds");
  for (const auto& number : options["numbers"]) {
    if (number["key"] == "gw.steps") {
      EXPECT_EQ(number["max"], 1e8);
    }
    if (number["key"] == "seeds") {
      EXPECT_EQ(number["max"], seeds["max"]);
    }
  }
}

TEST(LaunchForm, OverridesApplyToEveryEnvironment) {
  const json config = build_config({{"preset", "standard"},
                                    {"name", "mine"},
                                    {"config",
                                     {{"environments", {"factory", "simple-shapes"}},
                                      {"algorithms", {"ppo"}},
                                      {"regimes", {"low"}},
                                      {"seeds", 3},
                                      {"gw", {{"steps", 123}}},
                                      {"a2c", {{"timesteps", 5}}}}}});
  const auto c = experiment::parse_config(config);
  EXPECT_EQ(c.name, "mine");
  EXPECT_EQ(c.regimes, std::vector<std::string>{"low"});
  EXPECT_EQ(c.seeds.size(), 3u);
  ASSERT_EQ(c.environments.size(), 2u);
  for (const auto& env : c.environments) {
    EXPECT_EQ(env.gw.at("steps"), 123);
    EXPECT_EQ(env.algorithms, std::vector<std::string>{"ppo"});
    EXPECT_FALSE(env.algorithm_params.count("a2c"));  // a2c settings dropped with a2c
  }
  EXPECT_EQ(matching_preset(c.to_json()), "custom");
}

// The experiment table's switches (models_per_seed) reach the config from a preset's form.
TEST(LaunchForm, ExperimentSwitchesFromTheForm) {
  const auto on = experiment::parse_config(
      build_config({{"preset", "quick"}, {"config", {{"models_per_seed", true}}}}));
  EXPECT_TRUE(on.models_per_seed);
  EXPECT_FALSE(experiment::parse_config(build_config({{"preset", "quick"}})).models_per_seed);
  EXPECT_EQ(matching_preset(on.to_json()), "custom");
}

// The failing-sensor choice: the preset's grids for the settings kept, none turns the block
// off, and a preset without one gets the default grids.
TEST(LaunchForm, FailingSensorSettingsOverThePresetsGrids) {
  auto robustness = [](const std::string& preset, const json& settings) {
    const json c = experiment::parse_config(
                       build_config({{"preset", preset},
                                     {"config", {{"robustness", {{"settings", settings}}}}}}))
                       .to_json();
    return c.value("robustness", json());
  };
  const json all = launch_form_options()["presets"];
  for (const auto& p : all) {
    if (p["name"] == "quick") {
      EXPECT_EQ(p["config"]["robustness"]["settings"].size(), 6u);  // every setting
    }
  }
  const json quick = robustness("quick", {"switch", "noise"});
  EXPECT_EQ(quick["settings"], json({"switch", "noise"}));
  EXPECT_EQ(quick["switch_steps"], json({25, 50}));  // quick's grids, not the defaults
  EXPECT_EQ(quick["noise"], json({0.1, 0.3}));
  EXPECT_FALSE(quick.contains("flicker"));
  EXPECT_TRUE(robustness("quick", json::array()).is_null());
  const json smoke = robustness("smoke", {"flicker"});
  EXPECT_EQ(smoke["flicker"], json({0.1, 0.25, 0.5}));
  EXPECT_THROW(build_config({{"preset", "quick"}, {"config", {{"robustness", {{"switch", 1}}}}}}),
               ApiError);
  try {
    experiment::parse_config(build_config(
        {{"preset", "quick"}, {"config", {{"robustness", {{"settings", {"unplug"}}}}}}}));
    FAIL() << "an unknown setting was accepted";
  } catch (const experiment::ConfigError& e) {
    EXPECT_EQ(e.field, "config.robustness.settings[0]");
  }
}

// The grids are form fields too: a grid given replaces the preset's, the others stay; a
// bad value is refused by the config's validation under its JSON path, a grid of a
// setting not chosen and an unknown key by the form.
TEST(LaunchForm, RobustnessGridsFromTheForm) {
  auto config_of = [](const std::string& preset, const json& robustness) {
    return experiment::parse_config(
               build_config({{"preset", preset}, {"config", {{"robustness", robustness}}}}))
        .to_json()["robustness"];
  };
  const json quick =
      config_of("quick", {{"settings", {"switch", "flicker"}}, {"flicker", {0.2, 0.6}}});
  EXPECT_EQ(quick["flicker"], json({0.2, 0.6}));
  EXPECT_EQ(quick["switch_steps"], json({25, 50}));  // quick's
  const json smoke = config_of("smoke", {{"settings", {"noise"}}, {"noise", {1}}, {"episodes", 2}});
  EXPECT_EQ(smoke["noise"], json({1}));
  EXPECT_EQ(smoke["episodes"], 2);
  auto field_of = [](const json& robustness) {
    return refused_field({{"preset", "smoke"}, {"config", {{"robustness", robustness}}}});
  };
  EXPECT_EQ(field_of({{"settings", {"flicker"}}, {"flicker", {0.2, 1.5}}}),
            "config:config.robustness.flicker[1]");
  EXPECT_EQ(field_of({{"settings", {"flicker"}}, {"flicker", {0.2, 0.2}}}),
            "config:config.robustness.flicker[1]");
  EXPECT_EQ(field_of({{"settings", {"flicker"}}, {"noise", {0.1}}}),
            "config:config.robustness.noise");
  EXPECT_EQ(field_of({{"settings", json::array()}, {"noise", {0.1}}}),
            "api:config.robustness.noise");
  EXPECT_EQ(field_of({{"settings", {"flicker"}}, {"colour", 1}}), "api:config.robustness.colour");
  // /api/options marks the grids as lists with rl's default grids.
  for (const auto& s : launch_form_options()["settings"]["robustness"]) {
    EXPECT_EQ(s.value("list", false), s["name"] != "episodes") << s["name"];
    if (s["name"] == "flicker") {
      EXPECT_EQ(s["default"], json({0.1, 0.25, 0.5}));
    }
  }
}

// Where the stages run: the form's executor block goes into the config as it is (the
// config's validation names its fields), and /api/options describes the choice.
TEST(LaunchForm, ExecutorBlockAndChoice) {
  const json block = {
      {"kind", "slurm"}, {"partition", "cpu"}, {"stages", {{"vae", {{"cpus", 16}}}}}};
  const json config = build_config({{"preset", "smoke"}, {"config", {{"executor", block}}}});
  EXPECT_EQ(config["executor"], block);
  experiment::parse_config(config);  // valid
  try {
    experiment::parse_config(build_config(
        {{"preset", "smoke"}, {"config", {{"executor", {{"kind", "slurm"}, {"cpus", 0}}}}}}));
    FAIL() << "cpus 0 was accepted";
  } catch (const experiment::ConfigError& e) {
    EXPECT_EQ(e.field, "config.executor.cpus");
  }
  const json off = executor_form(false, json::object());
  EXPECT_EQ(off["slurm"], false);
  EXPECT_EQ(off["default"], json({{"kind", "local"}}));
  const json on = executor_form(true, {{"kind", "slurm"}, {"partition", "gpu"}});
  EXPECT_EQ(on["default"]["partition"], "gpu");
  bool stages = false;
  for (const auto& s : on["settings"]) stages |= s["name"] == "stages" && s["type"] == "table";
  EXPECT_TRUE(stages);
}

TEST(LaunchForm, BadOverridesNameTheFormField) {
  const auto field_of = refused_field;
  EXPECT_EQ(field_of({{"preset", "nope"}}), "api:preset");
  EXPECT_EQ(field_of({{"preset", "smoke"}, {"config", {{"colour", 1}}}}), "api:config.colour");
  EXPECT_EQ(field_of({{"preset", "smoke"}, {"config", {{"regimes", "full"}}}}),
            "api:config.regimes");
  EXPECT_EQ(field_of({{"preset", "smoke"}, {"config", {{"gw", 5}}}}), "api:config.gw");
  EXPECT_EQ(field_of({{"preset", "smoke"}, {"config", {{"environments", json::array()}}}}),
            "api:config.environments");
  EXPECT_EQ(field_of({{"preset", "smoke"}, {"config", {{"gw", {{"steps", -1}}}}}}),
            "config:config.gw.steps");
  EXPECT_EQ(field_of({{"preset", "smoke"}, {"config", {{"gw", {{"stepz", 1}}}}}}),
            "config:config.gw.stepz");
  EXPECT_EQ(field_of({{"preset", "smoke"}, {"config", {{"algorithms", {"sac"}}}}}),
            "config:config.algorithms");
  EXPECT_EQ(field_of({{"preset", "smoke"}, {"config", {{"environments", {"mars"}}}}}),
            "config:config.environments");
  EXPECT_EQ(field_of({{"preset", "smoke"}, {"config", {{"seeds", 0}}}}), "config:config.seeds");
  EXPECT_EQ(field_of({{"preset", "smoke"}, {"config", {{"regimes", {"full", "full"}}}}}),
            "config:config.regimes[1]");
  EXPECT_EQ(field_of({{"preset", "smoke"}, {"config", {{"seeds", 1}}}}), "accepted");
  EXPECT_EQ(field_of({{"preset", "smoke"}, {"config", {{"models_per_seed", 1}}}}),
            "config:config.models_per_seed");
  // A complete config (no preset) keeps the pipeline's own paths.
  EXPECT_EQ(field_of({{"config", {{"environments", {{"factory", {{"gw", {{"steps", 0}}}}}}}}}}),
            "config:config.environments.factory.gw.steps");
  EXPECT_EQ(field_of(json::object()), "api:preset");
}

}  // namespace
}  // namespace gwrl::server
