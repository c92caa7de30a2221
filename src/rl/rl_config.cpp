// Defaults, presets and JSON (de)serialisation of the RL hyper-parameters. Defaults are
// SB3 2.2's PPO/A2C constructor defaults; see docs/design.md section 7.
#include "rl/rl_config.h"

#include <cmath>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace gwrl::rl {
namespace {

using nlohmann::json;

[[noreturn]] void bad_field(const std::string& field, const std::string& what) {
  throw std::invalid_argument("rl config: field '" + field + "': " + what);
}

void require(bool ok, const std::string& field, const std::string& what) {
  if (!ok) bad_field(field, what);
}

double get_number(const json& v, const std::string& field) {
  if (!v.is_number()) bad_field(field, "expected a number, got " + v.dump());
  return v.get<double>();
}

int get_int(const json& v, const std::string& field) {
  const double d = get_number(v, field);
  if (std::floor(d) != d || std::abs(d) > 2e9)
    bad_field(field, "expected an integer, got " + v.dump());
  return static_cast<int>(d);
}

std::vector<int> get_int_list(const json& v, const std::string& field) {
  if (!v.is_array()) bad_field(field, "expected a list of layer sizes, got " + v.dump());
  std::vector<int> out;
  for (const auto& x : v) out.push_back(get_int(x, field));
  return out;
}

// One entry per field: how to read it from JSON and how to write it back.
struct Field {
  std::function<void(AlgoConfig&, const json&, const std::string&)> read;
  std::function<json(const AlgoConfig&)> write;
};

template <typename T>
Field number_field(T AlgoConfig::*member) {
  return {[member](AlgoConfig& c, const json& v, const std::string& f) {
            if constexpr (std::is_same_v<T, int>)
              c.*member = get_int(v, f);
            else
              c.*member = static_cast<T>(get_number(v, f));
          },
          [member](const AlgoConfig& c) { return json(c.*member); }};
}

const std::map<std::string, Field>& fields() {
  static const std::map<std::string, Field> f = [] {
    std::map<std::string, Field> m;
    m["algo"] = {[](AlgoConfig& c, const json& v, const std::string& f) {
                   if (!v.is_string()) bad_field(f, "expected \"ppo\" or \"a2c\"");
                   try {
                     c.algo = parse_algo(v.get<std::string>());
                   } catch (const std::invalid_argument& e) {
                     bad_field(f, e.what());
                   }
                 },
                 [](const AlgoConfig& c) { return json(algo_name(c.algo)); }};
    m["n_envs"] = number_field(&AlgoConfig::n_envs);
    m["n_steps"] = number_field(&AlgoConfig::n_steps);
    m["batch_size"] = number_field(&AlgoConfig::batch_size);
    m["epochs"] = number_field(&AlgoConfig::n_epochs);
    m["lr"] = number_field(&AlgoConfig::learning_rate);
    m["gamma"] = number_field(&AlgoConfig::gamma);
    m["gae_lambda"] = number_field(&AlgoConfig::gae_lambda);
    m["clip"] = number_field(&AlgoConfig::clip_range);
    m["ent_coef"] = number_field(&AlgoConfig::ent_coef);
    m["vf_coef"] = number_field(&AlgoConfig::vf_coef);
    m["max_grad_norm"] = number_field(&AlgoConfig::max_grad_norm);
    m["target_kl"] = number_field(&AlgoConfig::target_kl);
    m["adam_beta1"] = number_field(&AlgoConfig::adam_beta1);
    m["adam_beta2"] = number_field(&AlgoConfig::adam_beta2);
    m["adam_eps"] = number_field(&AlgoConfig::adam_eps);
    m["rms_alpha"] = number_field(&AlgoConfig::rms_alpha);
    m["rms_eps"] = number_field(&AlgoConfig::rms_eps);
    m["stats_window"] = number_field(&AlgoConfig::stats_window);
    m["normalize_advantage"] = {[](AlgoConfig& c, const json& v, const std::string& f) {
                                  if (!v.is_boolean()) bad_field(f, "expected true or false");
                                  c.normalize_advantage = v.get<bool>();
                                },
                                [](const AlgoConfig& c) { return json(c.normalize_advantage); }};
    auto string_field = [](std::string AlgoConfig::*member) {
      return Field{[member](AlgoConfig& c, const json& v, const std::string& f) {
                     if (!v.is_string()) bad_field(f, "expected a string, got " + v.dump());
                     c.*member = v.get<std::string>();
                   },
                   [member](const AlgoConfig& c) { return json(c.*member); }};
    };
    m["lr_schedule"] = string_field(&AlgoConfig::lr_schedule);
    m["optimizer"] = string_field(&AlgoConfig::optimizer);
    m["pi_hidden"] = {[](AlgoConfig& c, const json& v, const std::string& f) {
                        c.policy.pi_hidden = get_int_list(v, f);
                      },
                      [](const AlgoConfig& c) { return json(c.policy.pi_hidden); }};
    m["vf_hidden"] = {[](AlgoConfig& c, const json& v, const std::string& f) {
                        c.policy.vf_hidden = get_int_list(v, f);
                      },
                      [](const AlgoConfig& c) { return json(c.policy.vf_hidden); }};
    m["ortho_init"] = {[](AlgoConfig& c, const json& v, const std::string& f) {
                         if (!v.is_boolean()) bad_field(f, "expected true or false");
                         c.policy.ortho_init = v.get<bool>();
                       },
                       [](const AlgoConfig& c) { return json(c.policy.ortho_init); }};
    m["log_std_init"] = {[](AlgoConfig& c, const json& v, const std::string& f) {
                           c.policy.log_std_init = static_cast<float>(get_number(v, f));
                         },
                         [](const AlgoConfig& c) { return json(c.policy.log_std_init); }};
    return m;
  }();
  return f;
}

}  // namespace

Algo parse_algo(const std::string& name) {
  if (name == "ppo") return Algo::ppo;
  if (name == "a2c") return Algo::a2c;
  throw std::invalid_argument("unknown algorithm '" + name + "' (known: ppo, a2c)");
}

std::string algo_name(Algo algo) { return algo == Algo::ppo ? "ppo" : "a2c"; }

void AlgoConfig::validate() const {
  require(n_envs >= 1, "n_envs", "must be >= 1");
  require(n_steps >= 1, "n_steps", "must be >= 1");
  require(n_epochs >= 1, "epochs", "must be >= 1");
  require(batch_size >= 1, "batch_size", "must be >= 1");
  if (algo == Algo::ppo)
    require(static_cast<long long>(n_steps) * n_envs > 1, "n_steps",
            "n_steps * n_envs must be > 1 for PPO (advantage normalisation)");
  require(learning_rate > 0 && std::isfinite(learning_rate), "lr", "must be > 0");
  require(lr_schedule == "constant" || lr_schedule == "linear", "lr_schedule",
          "must be \"constant\" or \"linear\", got \"" + lr_schedule + "\"");
  require(gamma >= 0 && gamma <= 1, "gamma", "must be in [0, 1]");
  require(gae_lambda >= 0 && gae_lambda <= 1, "gae_lambda", "must be in [0, 1]");
  require(clip_range > 0, "clip", "must be > 0");
  require(ent_coef >= 0, "ent_coef", "must be >= 0");
  require(vf_coef >= 0, "vf_coef", "must be >= 0");
  require(max_grad_norm > 0, "max_grad_norm", "must be > 0");
  require(optimizer == "adam" || optimizer == "rmsprop", "optimizer",
          "must be \"adam\" or \"rmsprop\", got \"" + optimizer + "\"");
  require(adam_beta1 >= 0 && adam_beta1 < 1, "adam_beta1", "must be in [0, 1)");
  require(adam_beta2 >= 0 && adam_beta2 < 1, "adam_beta2", "must be in [0, 1)");
  require(adam_eps > 0, "adam_eps", "must be > 0");
  require(rms_alpha >= 0 && rms_alpha < 1, "rms_alpha", "must be in [0, 1)");
  require(rms_eps > 0, "rms_eps", "must be > 0");
  require(stats_window >= 1, "stats_window", "must be >= 1");
  require(!policy.pi_hidden.empty(), "pi_hidden", "needs at least one layer");
  require(!policy.vf_hidden.empty(), "vf_hidden", "needs at least one layer");
  for (int h : policy.pi_hidden) require(h >= 1, "pi_hidden", "layer sizes must be >= 1");
  for (int h : policy.vf_hidden) require(h >= 1, "vf_hidden", "layer sizes must be >= 1");
}

AlgoConfig ppo_defaults() { return AlgoConfig{}; }

AlgoConfig a2c_defaults() {
  AlgoConfig c;
  c.algo = Algo::a2c;
  c.n_steps = 5;
  c.learning_rate = 7e-4;
  c.gae_lambda = 1.0;
  c.normalize_advantage = false;
  c.optimizer = "rmsprop";
  return c;
}

AlgoConfig authors_ppo() {
  AlgoConfig c;
  c.n_steps = 4096;
  c.batch_size = 128;
  c.gamma = 0.9;
  return c;
}

AlgoConfig algo_preset(const std::string& name) {
  if (name == "ppo") return ppo_defaults();
  if (name == "a2c") return a2c_defaults();
  if (name == "authors-ppo") return authors_ppo();
  throw std::invalid_argument("unknown algorithm preset '" + name +
                              "' (known: ppo, a2c, authors-ppo)");
}

// The names these fields had before they took the settings tables' (rl_settings.h), read
// so that policy checkpoints written then still load.
const std::map<std::string, std::string>& former_names() {
  static const std::map<std::string, std::string> m = {
      {"learning_rate", "lr"}, {"n_epochs", "epochs"}, {"clip_range", "clip"}};
  return m;
}

AlgoConfig algo_config_from_json(const json& j, AlgoConfig base) {
  if (!j.is_object()) throw std::invalid_argument("rl config: expected a JSON object");
  // The algorithm first: a2c and ppo differ in what other fields mean.
  if (j.contains("algo")) fields().at("algo").read(base, j.at("algo"), "algo");
  for (const auto& [given, value] : j.items()) {
    const auto former = former_names().find(given);
    const std::string key = former == former_names().end() ? given : former->second;
    const auto it = fields().find(key);
    if (it == fields().end()) {
      std::string known;
      for (const auto& [k, _] : fields()) known += (known.empty() ? "" : ", ") + k;
      bad_field(key, "unknown field (known: " + known + ")");
    }
    it->second.read(base, value, key);
  }
  base.validate();
  return base;
}

json algo_config_to_json(const AlgoConfig& config) {
  json j = json::object();
  for (const auto& [key, field] : fields()) j[key] = field.write(config);
  return j;
}

void apply_override(AlgoConfig& config, const std::string& key_value) {
  const auto eq = key_value.find('=');
  if (eq == std::string::npos || eq == 0)
    throw std::invalid_argument("rl config: override '" + key_value + "' is not key=value");
  const std::string key = key_value.substr(0, eq), text = key_value.substr(eq + 1);
  json value = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (value.is_discarded()) value = text;
  config = algo_config_from_json(json{{key, value}}, config);
}

}  // namespace gwrl::rl
