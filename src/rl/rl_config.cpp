// JSON (de)serialisation of the RL hyper-parameters, through rl_settings()'s table (its
// defaults are SB3 2.2's PPO, the presets overrides over them; docs/design.md section 7).
#include "rl/rl_config.h"

#include <nlohmann/json.hpp>
#include <stdexcept>

#include "rl/rl_settings.h"
#include "util/config_reader.h"

namespace gwrl::rl {
namespace {

using nlohmann::json;

// Each field of an AlgoConfig by its setting's name (rl_settings()), for both directions;
// `algo` is the one that needs a conversion.
template <class C, class Visit>
void algo_fields(C& c, Visit&& visit) {
  visit("n_envs", c.n_envs);
  visit("n_steps", c.n_steps);
  visit("batch_size", c.batch_size);
  visit("epochs", c.n_epochs);
  visit("lr", c.learning_rate);
  visit("lr_schedule", c.lr_schedule);
  visit("gamma", c.gamma);
  visit("gae_lambda", c.gae_lambda);
  visit("clip", c.clip_range);
  visit("normalize_advantage", c.normalize_advantage);
  visit("ent_coef", c.ent_coef);
  visit("vf_coef", c.vf_coef);
  visit("max_grad_norm", c.max_grad_norm);
  visit("target_kl", c.target_kl);
  visit("optimizer", c.optimizer);
  visit("adam_beta1", c.adam_beta1);
  visit("adam_beta2", c.adam_beta2);
  visit("adam_eps", c.adam_eps);
  visit("rms_alpha", c.rms_alpha);
  visit("rms_eps", c.rms_eps);
  visit("stats_window", c.stats_window);
  visit("pi_hidden", c.policy.pi_hidden);
  visit("vf_hidden", c.policy.vf_hidden);
  visit("ortho_init", c.policy.ortho_init);
  visit("log_std_init", c.policy.log_std_init);
}

// The names these fields had before they took the settings table's, read so that policy
// checkpoints written then still load.
const FormerNames& former_names() {
  static const FormerNames m = {
      {"learning_rate", "lr"}, {"n_epochs", "epochs"}, {"clip_range", "clip"}};
  return m;
}

json current_names(const json& j) { return with_current_names(j, former_names()); }

const ConfigReader<AlgoConfig> reader = {
    rl_settings, algo_config_to_json,
    [](const json& v, AlgoConfig& c) {
      algo_fields(c, json_reader(v));
      c.algo = parse_algo(v.at("algo"));
    },
    [](const AlgoConfig& c, const std::string& path) {
      if (c.algo == Algo::ppo && static_cast<long long>(c.n_steps) * c.n_envs <= 1)
        throw SettingError(field_path(path, "n_steps"),
                           "n_steps * n_envs must be > 1 for PPO (advantage normalisation)");
    },
    current_names};

}  // namespace

Algo parse_algo(const std::string& name) {
  if (name == "ppo") return Algo::ppo;
  if (name == "a2c") return Algo::a2c;
  throw std::invalid_argument("unknown algorithm '" + name + "' (known: ppo, a2c)");
}

std::string algo_name(Algo algo) { return algo == Algo::ppo ? "ppo" : "a2c"; }

void AlgoConfig::validate(const std::string& path) const { reader.validate(*this, path); }

AlgoConfig ppo_defaults() { return algo_preset("ppo"); }
AlgoConfig authors_ppo() { return algo_preset("authors-ppo"); }

AlgoConfig algo_preset(const std::string& name) {
  const json overrides = algo_preset_overrides(name);
  return algo_config_from_json(
      rl_settings().read_json(overrides, name, rl_settings().defaults_json("")), AlgoConfig{},
      name);
}

AlgoConfig algo_config_from_json(const json& j, AlgoConfig base, const std::string& path) {
  return reader.from_json(j, std::move(base), path);
}

json algo_config_to_json(const AlgoConfig& config) {
  json j = {{"algo", algo_name(config.algo)}};
  algo_fields(config, json_writer(j));
  return j;
}

void apply_override(AlgoConfig& config, const std::string& key_value, const std::string& path) {
  const auto eq = key_value.find('=');
  const std::string key = eq == std::string::npos ? key_value : key_value.substr(0, eq);
  const std::string name = current_name(key, former_names());
  const json v = rl_settings().read_override_json(
      eq == std::string::npos ? key_value : name + key_value.substr(eq), path,
      algo_config_to_json(config));
  config = algo_config_from_json(v, config, path);
}

}  // namespace gwrl::rl
