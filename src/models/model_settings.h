// The settings of the representation-model stages (vae, gw, avae) as the experiment config
// and `gwrl train` name them, declared once with their ranges, per-environment defaults
// and help (util/settings.h), and their translation into the trainers' configs. The `cpu`
// model preset is these defaults.
#pragma once

#include <map>
#include <string>

#include "models/model_config.h"
#include "util/settings.h"

namespace gwrl::models {

using Settings = std::map<std::string, double>;

const SettingTable& vae_settings();
const SettingTable& gw_settings();  // cycles_full / cycles_low: gamma = theta of the full GW
const SettingTable& avae_settings();

// A stage's settings (every name of the table) as the trainer's config for `env`.
VaeConfig vae_config(const std::string& env, const Settings& s);
// The coefficients are the paper's for (env, variant, regime), the full GW's cycle weights
// from cycles_full / cycles_low when `s` has them.
GwConfig gw_config(const std::string& env, GwVariant variant, Regime regime, const Settings& s);
AvaeConfig avae_config(const std::string& env, const Settings& s);

// The other way: a config's values under the table's names (GW: its regime's cycles_*),
// and the settings present in `s` written into a config.
Settings settings_of(const VaeConfig& c);
Settings settings_of(const GwConfig& c);
Settings settings_of(const AvaeConfig& c);
void apply_settings(VaeConfig& c, const Settings& s);
void apply_settings(GwConfig& c, const Settings& s);
void apply_settings(AvaeConfig& c, const Settings& s);

}  // namespace gwrl::models
