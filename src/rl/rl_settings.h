// The settings of the on-policy algorithms, declared once with their ranges, defaults
// (SB3 2.2's PPO) and help (util/settings.h): rl_settings() names every field of an
// rl::AlgoConfig (its JSON, `--set`, `gwrl train policy`'s flags); the presets (SB3's A2C,
// the authors' PPO) are overrides over it; the policy stages' tables (ppo, a2c) are the
// part the experiment config sets, with the preset's defaults, plus `timesteps`.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rl/rl_config.h"
#include "util/settings.h"

namespace gwrl::rl {

const SettingTable& rl_settings();

// "ppo" (the table's defaults), "a2c", "authors-ppo"; throws naming the known ones.
const std::vector<std::string>& algo_preset_names();
nlohmann::json algo_preset_overrides(const std::string& preset);

const SettingTable& ppo_settings();
const SettingTable& a2c_settings();
const SettingTable& algo_settings(Algo algo);

// A policy stage's settings (names of the algorithm's table; `timesteps`, the run's length,
// is not the algorithm's and is left out) over the algorithm's SB3 defaults; validated.
AlgoConfig algo_config(Algo algo, const std::map<std::string, double>& s);

}  // namespace gwrl::rl
