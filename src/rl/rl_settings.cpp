// The policy stages' settings tables and their translation (see rl_settings.h).
#include "rl/rl_settings.h"

#include <cmath>

namespace gwrl::rl {
namespace {

using T = Setting::Type;
constexpr T kInt = T::kInt, kNumber = T::kNumber;

// The settings PPO and A2C share, with A2C's defaults where they differ.
std::vector<Setting> common(bool a2c) {
  return {{"timesteps", kInt, 1, 1e10, 200000, {}, "environment steps of training"},
          {"n_steps", kInt, 1, 1e7, a2c ? 5.0 : 2048.0, {}, "rollout length per environment copy"},
          {"lr",
           kNumber,
           1e-8,
           1,
           a2c ? 7e-4 : 3e-4,
           {},
           a2c ? "RMSprop learning rate" : "Adam learning rate"},
          {"gamma", kNumber, 0, 1, 0.99, {}, "discount factor"},
          {"gae_lambda", kNumber, 0, 1, a2c ? 1.0 : 0.95, {}, "GAE lambda"},
          {"ent_coef", kNumber, 0, 10, 0, {}, "entropy bonus weight"},
          {"vf_coef", kNumber, 0, 100, 0.5, {}, "value loss weight"},
          {"max_grad_norm", kNumber, 0, 1e6, 0.5, {}, "global gradient norm clip"},
          {"n_envs", kInt, 1, 1024, 1, {}, "parallel environment copies"}};
}

}  // namespace

const SettingTable& ppo_settings() {
  static const SettingTable t("ppo", [] {
    std::vector<Setting> s = common(false);
    // In the experiment config's order: timesteps, n_steps, batch_size, epochs, lr, ...
    s.insert(s.begin() + 2, Setting{"batch_size", kInt, 1, 1e7, 64, {}, "minibatch size"});
    s.insert(s.begin() + 3, Setting{"epochs", kInt, 1, 1000, 10, {}, "passes over each rollout"});
    s.insert(s.begin() + 7, Setting{"clip", kNumber, 0, 10, 0.2, {}, "PPO clip range"});
    return s;
  }());
  return t;
}

const SettingTable& a2c_settings() {
  static const SettingTable t("a2c", common(true));
  return t;
}

const SettingTable& algo_settings(Algo algo) {
  return algo == Algo::a2c ? a2c_settings() : ppo_settings();
}

AlgoConfig algo_config(Algo algo, const std::map<std::string, double>& s) {
  AlgoConfig a = algo == Algo::a2c ? a2c_defaults() : ppo_defaults();
  auto i = [&](const char* name) { return int(std::llround(s.at(name))); };
  a.n_envs = i("n_envs");
  a.n_steps = i("n_steps");
  a.learning_rate = s.at("lr");
  a.gamma = s.at("gamma");
  a.gae_lambda = s.at("gae_lambda");
  a.ent_coef = s.at("ent_coef");
  a.vf_coef = s.at("vf_coef");
  a.max_grad_norm = s.at("max_grad_norm");
  if (algo == Algo::ppo) {
    a.batch_size = i("batch_size");
    a.n_epochs = i("epochs");
    a.clip_range = s.at("clip");
  }
  a.validate();
  return a;
}

}  // namespace gwrl::rl
