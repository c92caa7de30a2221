// Hyper-parameters of the on-policy algorithms (PPO, A2C) and of the actor-critic policy,
// with Stable-Baselines3 2.2 defaults (docs/design.md section 7) and the authors' PPO preset.
// Every field is a setting of rl_settings.h's table (lr, epochs, clip, ...), which reads the
// JSON, refuses unknown or ill-typed fields and names the bad one.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace gwrl::rl {

enum class Algo { ppo, a2c };
Algo parse_algo(const std::string& name);  // "ppo" | "a2c", throws std::invalid_argument
std::string algo_name(Algo algo);

// The configs hold no defaults of their own: every default is rl_settings()'s (SB3 2.2's
// PPO, the actor-critic of net_arch dict(pi=[64, 64], vf=[64, 64]) with Tanh), and
// algo_preset() below builds one from it. A config
// value-initialised here is all zeros, which validate() refuses.
struct PolicyConfig {
  std::vector<int> pi_hidden;
  std::vector<int> vf_hidden;
  bool ortho_init{};     // gains sqrt(2) hidden, 0.01 action head, 1 value head
  float log_std_init{};  // continuous actions only
};

struct AlgoConfig {
  Algo algo{};
  // n_steps is per environment: one rollout holds n_steps * n_envs transitions. n_envs 1
  // is SB3's single-environment (DummyVecEnv of one) setting the authors used.
  int n_envs{};
  int n_steps{};
  int batch_size{};  // PPO minibatch size (A2C uses the whole rollout)
  int n_epochs{};    // PPO only
  double learning_rate{};
  std::string lr_schedule;  // "constant" | "linear" (SB3 progress_remaining)
  double gamma{};
  double gae_lambda{};
  double clip_range{};  // PPO only
  bool normalize_advantage{};
  double ent_coef{};
  double vf_coef{};
  double max_grad_norm{};
  double target_kl{};  // <= 0: no early stopping (SB3 target_kl=None)
  // Optimiser: Adam for PPO, RMSprop for A2C (SB3 use_rms_prop=True), PyTorch semantics.
  std::string optimizer;  // "adam" | "rmsprop"
  double adam_beta1{}, adam_beta2{}, adam_eps{};
  double rms_alpha{}, rms_eps{};
  // Episode statistics (rollout/ep_rew_mean, ep_len_mean) average the last this many.
  int stats_window{};
  PolicyConfig policy;

  // Throws SettingError (a std::invalid_argument) naming the first bad field under `path`.
  void validate(const std::string& path = "rl config") const;
};

// The presets of rl_settings.h: the settings table's defaults with the preset's overrides.
AlgoConfig ppo_defaults();  // SB3 PPO defaults: every setting of rl_settings() at its default
AlgoConfig authors_ppo();   // PPO with n_steps 4096, batch 128, gamma 0.9
// "ppo" (ppo_defaults()), "a2c" (SB3 A2C: n_steps 5, lr 7e-4, RMSprop, lambda 1),
// "authors-ppo" (authors_ppo())
AlgoConfig algo_preset(const std::string& name);

// Applies the fields present in `j` (an object, names of rl_settings()) on top of `base`
// (ppo_defaults() for a checkpoint that may predate a setting);
// unknown fields, wrong types and invalid values throw SettingError naming the JSON path
// ("rl config.gamma: must be in [0, 1] (got 1.5)").
AlgoConfig algo_config_from_json(const nlohmann::json& j, AlgoConfig base,
                                 const std::string& path = "rl config");
nlohmann::json algo_config_to_json(const AlgoConfig& config);
// Applies one "name=value" override (the value as the setting's type is written on a
// command line: 3e-4, linear, true, 64,64).
void apply_override(AlgoConfig& config, const std::string& key_value,
                    const std::string& path = "--set");

}  // namespace gwrl::rl
