// The settings of the policy stages (ppo, a2c) as the experiment config names them,
// declared once with their ranges, defaults (SB3 2.2's) and help (util/settings.h), and
// their translation into rl::AlgoConfig.
#pragma once

#include <map>
#include <string>

#include "rl/rl_config.h"
#include "util/settings.h"

namespace gwrl::rl {

const SettingTable& ppo_settings();
const SettingTable& a2c_settings();
const SettingTable& algo_settings(Algo algo);

// A policy stage's settings (every name of the algorithm's table, plus `timesteps`, which
// is the run's length, not the algorithm's) over the algorithm's SB3 defaults; validated.
AlgoConfig algo_config(Algo algo, const std::map<std::string, double>& s);

}  // namespace gwrl::rl
