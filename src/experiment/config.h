// An experiment of the paper (docs/design.md section 1) as a JSON config: environments with
// their dataset, model and algorithm settings, data regimes, representations, training
// modalities, policy seeds and evaluation episodes. Parsing validates everything before
// anything runs and names the offending field; the canonical JSON (every default filled
// in, keys sorted) is what the experiment stores and hashes.
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "envs/env_spec.h"
#include "util/settings.h"

namespace gwrl::experiment {

// A config that cannot run. `field` is the JSON path ("config.regimes[1]"), `message`
// what is wrong with it; what() is "field: message". The settings tables throw it too.
using ConfigError = SettingError;

// Numeric settings of one stage family (dataset, vae, gw, avae, ppo, a2c), by name.
using Params = std::map<std::string, double>;
// The table that declares a family's names, ranges, per-environment defaults and help:
// envs::dataset_settings, models::vae_settings, ..., rl::ppo_settings, rl::a2c_settings.
const SettingTable& family_settings(const std::string& family);
const std::vector<std::string>& families();  // dataset, vae, gw, avae, ppo, a2c
// The config's own fields: name, seed, seeds (a count; or a list of distinct seeds),
// eval_episodes, the lists (environments, regimes, representations, train_modalities),
// the robustness block (rl::robustness_settings) and the executor block.
const SettingTable& experiment_settings();
// An environment's object in config.environments: its algorithms (rl's `algo` choices)
// and each family's table, at that environment's defaults.
const SettingTable& environment_settings();

struct EnvConfig {
  std::string name;                     // "simple-shapes" | "factory"
  std::vector<std::string> algorithms;  // subset of {ppo, a2c}
  // The low regime pairs the environment's envs::EnvSpec::low_paired_fraction of the items.
  double low_paired_fraction() const { return envs::env_spec(name).low_paired_fraction; }
  Params dataset, vae, gw, avae;
  std::map<std::string, Params> algorithm_params;  // "ppo" -> {...}
};

// Beyond the paper: every policy also evaluated under failing sensors (rl/sensor.h), on the
// first `episodes` evaluation episodes per grid point. Off when `settings` is empty.
struct RobustnessConfig {
  std::vector<std::string> settings;                 // subset of rl::sensor_setting_names()
  std::map<std::string, std::vector<double>> grids;  // switch_steps, flicker, noise
  int64_t episodes = 0;                              // 0: eval_episodes
  bool enabled() const { return !settings.empty(); }
  nlohmann::json to_json() const;
};

struct ExperimentConfig {
  std::string name;
  uint64_t seed = 0;  // seeds the dataset and the representation models
  std::vector<EnvConfig> environments;
  std::vector<std::string> regimes;           // subset of {full, low}
  std::vector<std::string> representations;   // subset of {attr, v, gw, gw_nocycle, clip, avae}
  std::vector<std::string> train_modalities;  // subset of {attr, v}
  std::vector<int64_t> seeds;                 // policy seeds
  int64_t eval_episodes = 100;
  bool models_per_seed = false;  // a GW / AVAE per policy seed (in the canonical JSON when on)
  RobustnessConfig robustness;   // in the canonical JSON only when enabled

  nlohmann::json to_json() const;  // canonical: every field, defaults filled in
  std::string canonical() const { return to_json().dump(); }
  const EnvConfig& env(const std::string& name) const;
};

// Validates and fills defaults; throws ConfigError naming the first bad field.
ExperimentConfig parse_config(const nlohmann::json& j);
// A config file's text as JSON, not yet checked (a syntax error, or a number JSON cannot
// hold, is a ConfigError on "config").
nlohmann::json parse_config_json(const std::string& text);

const std::vector<std::string>& known_environments();
const std::vector<std::string>& known_regimes();
const std::vector<std::string>& known_representations();
const std::vector<std::string>& known_algorithms();   // rl's `algo` choices
bool is_unimodal(const std::string& representation);  // attr, v

}  // namespace gwrl::experiment
