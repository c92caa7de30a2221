// The settings of the representation models (vae, gw, avae), declared once with their
// ranges, per-environment defaults and help (util/settings.h): the stage tables name what
// the experiment config and `gwrl train` set; the config tables add what a model's JSON
// (its checkpoint's config) holds besides (env, variant, regime, coefficients, ...). The
// `cpu` model preset is the tables' defaults, `paper` a set of overrides over them.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "models/model_config.h"
#include "util/settings.h"

namespace gwrl::models {

using Settings = std::map<std::string, double>;

// The stages' settings (experiment config, `gwrl train` flags).
const SettingTable& vae_settings();
const SettingTable& gw_settings();  // cycles_full / cycles_low: gamma = theta of the full GW
const SettingTable& avae_settings();

// Every field of a model's JSON config: the stage's settings (GW: but cycles_*, which the
// coefficients carry) and the rest.
const SettingTable& vae_config_settings();
const SettingTable& gw_config_settings();
const SettingTable& avae_config_settings();

// The stage settings a model preset ("cpu", "paper") sets over the tables' defaults, for
// `family` (vae, gw, avae) in `env`; "cpu" sets none. Throws naming the known presets.
nlohmann::json preset_overrides(const std::string& family, const std::string& env,
                                const std::string& preset);

// A stage's settings (every name of its table) as the trainer's config for `env`.
VaeConfig vae_config(const std::string& env, const Settings& s);
// The coefficients are the paper's for (env, variant, regime), the full GW's cycle weights
// from cycles_full / cycles_low when `s` has them.
GwConfig gw_config(const std::string& env, GwVariant variant, Regime regime, const Settings& s);
AvaeConfig avae_config(const std::string& env, const Settings& s);

}  // namespace gwrl::models
