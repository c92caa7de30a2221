// The algorithms' settings table, presets and stage tables (see rl_settings.h).
#include "rl/rl_settings.h"

#include <stdexcept>

namespace gwrl::rl {
namespace {

using nlohmann::json;
using T = Setting::Type;
constexpr T kInt = T::kInt, kNumber = T::kNumber;
constexpr double kBelowOne = 1 - 1e-9;  // for [0, 1)

}  // namespace

const SettingTable& rl_settings() {
  static const SettingTable t(
      "rl",
      {Setting::choice("algo", {"ppo", "a2c"}, "ppo", "algorithm"),
       {"n_envs", kInt, 1, 1024, 1, {}, "parallel environment copies"},
       {"n_steps", kInt, 1, 1e7, 2048, {}, "rollout length per environment copy"},
       {"batch_size", kInt, 1, 1e7, 64, {}, "PPO minibatch size (A2C uses the whole rollout)"},
       {"epochs", kInt, 1, 1000, 10, {}, "PPO passes over each rollout"},
       {"lr", kNumber, 1e-8, 1, 3e-4, {}, "learning rate (Adam for PPO, RMSprop for A2C)"},
       Setting::choice("lr_schedule", {"constant", "linear"}, "constant",
                       "learning rate schedule (linear: SB3's progress_remaining)"),
       {"gamma", kNumber, 0, 1, 0.99, {}, "discount factor"},
       {"gae_lambda", kNumber, 0, 1, 0.95, {}, "GAE lambda"},
       {"clip", kNumber, 1e-6, 10, 0.2, {}, "PPO clip range"},
       Setting::boolean("normalize_advantage", true, "normalise the advantages per minibatch"),
       {"ent_coef", kNumber, 0, 10, 0, {}, "entropy bonus weight"},
       {"vf_coef", kNumber, 0, 100, 0.5, {}, "value loss weight"},
       {"max_grad_norm", kNumber, 1e-8, 1e6, 0.5, {}, "global gradient norm clip"},
       {"target_kl", kNumber, 0, 1e6, 0, {}, "PPO early stop per rollout (0: none, SB3's None)"},
       Setting::choice("optimizer", {"adam", "rmsprop"}, "adam", "optimiser, PyTorch semantics"),
       {"adam_beta1", kNumber, 0, kBelowOne, 0.9, {}, "Adam beta1"},
       {"adam_beta2", kNumber, 0, kBelowOne, 0.999, {}, "Adam beta2"},
       {"adam_eps", kNumber, 1e-12, 1, 1e-5, {}, "Adam epsilon"},
       {"rms_alpha", kNumber, 0, kBelowOne, 0.99, {}, "RMSprop smoothing constant"},
       {"rms_eps", kNumber, 1e-12, 1, 1e-5, {}, "RMSprop epsilon"},
       {"stats_window", kInt, 1, 1e6, 100, {}, "episodes averaged by ep_rew_mean, ep_len_mean"},
       Setting::int_list("pi_hidden", 1, 65536, {64, 64}, "hidden layer sizes of the actor"),
       Setting::int_list("vf_hidden", 1, 65536, {64, 64}, "hidden layer sizes of the critic"),
       Setting::boolean("ortho_init", true,
                        "orthogonal init: gains sqrt(2) hidden, 0.01 action head, 1 value head"),
       {"log_std_init", kNumber, -20, 20, 0, {}, "initial log std (continuous actions)"}});
  return t;
}

const std::vector<std::string>& algo_preset_names() {
  static const std::vector<std::string> v = {"ppo", "a2c", "authors-ppo"};
  return v;
}

json algo_preset_overrides(const std::string& preset) {
  if (preset == "ppo") return json::object();
  // SB3 2.2's A2C constructor defaults, where they differ from its PPO's.
  if (preset == "a2c")
    return {{"algo", "a2c"},
            {"n_steps", 5},
            {"lr", 7e-4},
            {"gae_lambda", 1.0},
            {"normalize_advantage", false},
            {"optimizer", "rmsprop"}};
  // The authors' PPO (docs/design.md section 7).
  if (preset == "authors-ppo") return {{"n_steps", 4096}, {"batch_size", 128}, {"gamma", 0.9}};
  throw std::invalid_argument("unknown algorithm preset '" + preset +
                              "' (known: " + join_names(algo_preset_names()) + ")");
}

namespace {

// `timesteps` and the named settings of rl_settings(), with `preset`'s defaults.
SettingTable stage_table(const std::string& family, const std::string& preset,
                         const std::vector<std::string>& names) {
  std::vector<Setting> s = {
      {"timesteps", kInt, 1, 1e10, 200000, {}, "environment steps of training"}};
  const SettingTable part = rl_settings().select(family, names, algo_preset_overrides(preset));
  s.insert(s.end(), part.settings().begin(), part.settings().end());
  return SettingTable(family, std::move(s));
}

}  // namespace

const SettingTable& ppo_settings() {
  static const SettingTable t =
      stage_table("ppo", "ppo",
                  {"n_steps", "batch_size", "epochs", "lr", "gamma", "gae_lambda", "clip",
                   "ent_coef", "vf_coef", "max_grad_norm", "n_envs"});
  return t;
}

const SettingTable& a2c_settings() {
  static const SettingTable t = stage_table(
      "a2c", "a2c",
      {"n_steps", "lr", "gamma", "gae_lambda", "ent_coef", "vf_coef", "max_grad_norm", "n_envs"});
  return t;
}

const SettingTable& algo_settings(Algo algo) {
  return algo == Algo::a2c ? a2c_settings() : ppo_settings();
}

AlgoConfig algo_config(Algo algo, const std::map<std::string, double>& s) {
  json j = settings_json(s);
  j.erase("timesteps");
  return algo_config_from_json(j, algo_preset(algo_name(algo)), algo_name(algo));
}

}  // namespace gwrl::rl
