// Parsing and validation of experiment configs (see config.h). Every stage setting is
// declared once, in the settings table of the library that runs the stage.
#include "experiment/config.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "envs/dataset_settings.h"
#include "experiment/executor_options.h"
#include "models/model_settings.h"
#include "rl/rl_settings.h"
#include "rl/sensor.h"

namespace gwrl::experiment {
namespace {

std::string join(const std::vector<std::string>& v) { return join_names(v); }
std::string show(const nlohmann::json& j) { return show_json(j); }

void check_keys(const nlohmann::json& obj, const std::string& path,
                const std::vector<std::string>& allowed) {
  for (auto it = obj.begin(); it != obj.end(); ++it)
    if (std::find(allowed.begin(), allowed.end(), it.key()) == allowed.end())
      throw ConfigError(path + "." + it.key(),
                        "unknown field (expected one of " + join(allowed) + ")");
}

const nlohmann::json& require_object(const nlohmann::json& j, const std::string& path) {
  if (!j.is_object()) throw ConfigError(path, "must be an object (got " + show(j) + ")");
  return j;
}

// A list of distinct names from `allowed`; `what` names one entry in messages.
std::vector<std::string> name_list(const nlohmann::json& j, const std::string& path,
                                   const std::string& what,
                                   const std::vector<std::string>& allowed) {
  if (!j.is_array())
    throw ConfigError(path, "must be a list of " + what + "s (got " + show(j) + ")");
  if (j.empty()) throw ConfigError(path, "must name at least one " + what);
  std::vector<std::string> out;
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string p = path + "[" + std::to_string(i) + "]";
    if (!j[i].is_string()) throw ConfigError(p, "must be a string (got " + show(j[i]) + ")");
    const std::string v = j[i].get<std::string>();
    if (std::find(allowed.begin(), allowed.end(), v) == allowed.end())
      throw ConfigError(p, "unknown " + what + " '" + v + "' (expected " + join(allowed) + ")");
    if (std::find(out.begin(), out.end(), v) != out.end())
      throw ConfigError(p, what + " '" + v + "' listed twice");
    out.push_back(v);
  }
  return out;
}

double number(const nlohmann::json& j, const std::string& path, double min, double max,
              bool integer) {
  return read_number(j, path, min, max, integer);
}

Params parse_params(const nlohmann::json* j, const std::string& path, const std::string& family,
                    const std::string& env) {
  const SettingTable& table = family_settings(family);
  Params p = table.defaults(env);
  return j ? table.read(*j, path, std::move(p)) : p;
}

nlohmann::json params_json(const Params& p) { return settings_json(p); }

EnvConfig parse_env(const std::string& name, const nlohmann::json* j, const std::string& path) {
  EnvConfig e;
  e.name = name;
  e.algorithms = {"ppo"};
  if (j) {
    require_object(*j, path);
    check_keys(*j, path, {"algorithms", "dataset", "vae", "gw", "avae", "ppo", "a2c"});
    if (j->contains("algorithms"))
      e.algorithms =
          name_list((*j)["algorithms"], path + ".algorithms", "algorithm", known_algorithms());
  }
  auto sub = [&](const char* key) -> const nlohmann::json* {
    return j && j->contains(key) ? &(*j)[key] : nullptr;
  };
  e.dataset = parse_params(sub("dataset"), path + ".dataset", "dataset", name);
  e.vae = parse_params(sub("vae"), path + ".vae", "vae", name);
  e.gw = parse_params(sub("gw"), path + ".gw", "gw", name);
  e.avae = parse_params(sub("avae"), path + ".avae", "avae", name);
  for (const auto& a : e.algorithms)
    e.algorithm_params[a] = parse_params(sub(a.c_str()), path + "." + a, a, name);
  for (const auto& a : known_algorithms())
    if (sub(a.c_str()) && !e.algorithm_params.count(a))
      throw ConfigError(path + "." + a, "settings for algorithm '" + a + "', which is not in " +
                                            path + ".algorithms");
  return e;
}

// config.robustness: the settings (default: all), each one's grid (default:
// rl::robustness_default_grid), the episodes per grid point; values range-checked by
// rl::robustness_settings().
RobustnessConfig parse_robustness(const nlohmann::json& j, int64_t eval_episodes) {
  const std::string path = "config.robustness";
  require_object(j, path);
  const SettingTable& table = rl::robustness_settings();
  std::vector<std::string> keys = table.names();
  keys.push_back("settings");
  check_keys(j, path, keys);
  RobustnessConfig r;
  r.settings = j.contains("settings") ? name_list(j["settings"], path + ".settings", "setting",
                                                  rl::sensor_setting_names())
                                      : rl::sensor_setting_names();
  for (const auto& s : r.settings) {
    const std::string grid = rl::robustness_grid_of(s);
    if (!grid.empty() && !r.grids.count(grid)) r.grids[grid] = rl::robustness_default_grid(grid);
  }
  for (const auto& grid : {"switch_steps", "flicker", "noise"}) {
    if (!j.contains(grid)) continue;
    const std::string p = path + "." + grid;
    if (!r.grids.count(grid))
      throw ConfigError(p, "a grid for settings that are not in " + path + ".settings");
    const auto& list = j[grid];
    if (!list.is_array() || list.empty())
      throw ConfigError(p, "must be a non-empty list of numbers (got " + show(list) + ")");
    const Setting& s = *table.find(grid);
    std::vector<double> values;
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string ip = p + "[" + std::to_string(i) + "]";
      const double v = number(list[i], ip, s.min, s.max, s.type == Setting::Type::kInt);
      if (std::find(values.begin(), values.end(), v) != values.end())
        throw ConfigError(ip, "value " + show(list[i]) + " listed twice");
      values.push_back(v);
    }
    std::sort(values.begin(), values.end());
    r.grids[grid] = values;
  }
  const Setting& episodes = *table.find("episodes");
  if (j.contains("episodes"))
    r.episodes = int64_t(
        number(j["episodes"], path + ".episodes", episodes.min, double(eval_episodes), true));
  return r;
}

}  // namespace

const SettingTable& experiment_settings() {
  using T = Setting::Type;
  static const SettingTable t(
      "experiment",
      {{"seed", T::kInt, 0, 9e15, 0, {}, "seeds the dataset and the representation models"},
       {"seeds",
        T::kInt,
        1,
        1000,
        5,
        {},
        "policies trained per setting (seeds 0..n-1; a list in the JSON names them)"},
       {"eval_episodes", T::kInt, 1, 1e7, 100, {}, "per policy and test modality"},
       // The lists the launch form offers as checkboxes; `environments` may also be an
       // object in the JSON (name -> its families' settings).
       Setting::choice_list("environments", known_environments(), known_environments(),
                            "environments to run"),
       Setting::choice_list("regimes", {"full", "low"}, {"full", "low"},
                            "data regimes: every item paired, or the environment's low fraction"),
       Setting::choice_list("representations", {"attr", "v", "gw", "gw_nocycle", "clip", "avae"},
                            {"attr", "v", "gw", "gw_nocycle", "clip", "avae"},
                            "observation representations the policies are trained on"),
       Setting::choice_list("train_modalities", {"attr", "v"}, {"attr", "v"},
                            "the modalities a multimodal representation's policies are trained "
                            "on (each is tested on both)")});
  return t;
}

namespace {

// A list setting of the experiment table: `j`'s value at `key`, checked, or the default.
std::vector<std::string> read_names(const nlohmann::json& j, const char* key) {
  const Setting& s = *experiment_settings().find(key);
  return (j.contains(key) ? s.check(j[key], std::string("config.") + key) : s.value)
      .get<std::vector<std::string>>();
}

}  // namespace

nlohmann::json RobustnessConfig::to_json() const {
  nlohmann::json j;
  j["settings"] = settings;
  for (const auto& [grid, values] : grids) {
    j[grid] = nlohmann::json::array();
    for (double v : values)  // integral values as integers, as settings_json writes them
      j[grid].push_back(v == std::floor(v) && std::abs(v) < 9e15 ? nlohmann::json(int64_t(v))
                                                                 : nlohmann::json(v));
  }
  j["episodes"] = episodes;
  return j;
}

const std::vector<std::string>& families() {
  static const std::vector<std::string> f = {"dataset", "vae", "gw", "avae", "ppo", "a2c"};
  return f;
}

const SettingTable& family_settings(const std::string& family) {
  if (family == "dataset") return envs::dataset_settings();
  if (family == "vae") return models::vae_settings();
  if (family == "gw") return models::gw_settings();
  if (family == "avae") return models::avae_settings();
  if (family == "ppo") return rl::ppo_settings();
  if (family == "a2c") return rl::a2c_settings();
  throw std::invalid_argument("unknown settings family '" + family + "'");
}

const std::vector<std::string>& known_environments() {
  static const std::vector<std::string> v = [] {
    std::vector<std::string> names;
    for (const auto& s : envs::env_specs()) names.push_back(s.name);
    return names;
  }();
  return v;
}
const std::vector<std::string>& known_regimes() {
  return experiment_settings().find("regimes")->choices;
}
const std::vector<std::string>& known_representations() {
  return experiment_settings().find("representations")->choices;
}
const std::vector<std::string>& known_algorithms() {
  static const std::vector<std::string> v = {"ppo", "a2c"};
  return v;
}
bool is_unimodal(const std::string& r) { return r == "attr" || r == "v"; }

const EnvConfig& ExperimentConfig::env(const std::string& n) const {
  for (const auto& e : environments)
    if (e.name == n) return e;
  throw std::out_of_range("environment '" + n + "' is not in this experiment");
}

ExperimentConfig parse_config(const nlohmann::json& j) {
  require_object(j, "config");
  check_keys(j, "config",
             {"name", "seed", "environments", "regimes", "representations", "train_modalities",
              "seeds", "eval_episodes", "executor", "robustness"});
  // Where the stages run is checked here but is no part of what they compute, so it
  // stays out of the canonical config and its hash (the front end reads it).
  if (j.contains("executor")) read_executor(j["executor"], "config.executor");
  ExperimentConfig c;
  c.name = "experiment";
  if (j.contains("name")) {
    if (!j["name"].is_string() || j["name"].get<std::string>().empty())
      throw ConfigError("config.name", "must be a non-empty string (got " + show(j["name"]) + ")");
    c.name = j["name"].get<std::string>();
  }
  const SettingTable& top = experiment_settings();
  auto read = [&](const char* name, const nlohmann::json& v, const std::string& path) {
    const Setting& s = *top.find(name);
    return number(v, path, s.min, s.max, true);
  };
  c.seed = uint64_t(top.find("seed")->default_value);
  if (j.contains("seed")) c.seed = uint64_t(read("seed", j["seed"], "config.seed"));
  if (!j.contains("environments"))
    throw ConfigError("config.environments", "missing (name at least one environment)");
  const auto& envs = j["environments"];
  if (envs.is_array()) {
    for (const auto& n : read_names(j, "environments"))
      c.environments.push_back(parse_env(n, nullptr, "config.environments." + n));
  } else if (envs.is_object()) {
    if (envs.empty())
      throw ConfigError("config.environments", "must name at least one environment");
    for (auto it = envs.begin(); it != envs.end(); ++it) {
      const auto& known = known_environments();
      if (std::find(known.begin(), known.end(), it.key()) == known.end())
        throw ConfigError("config.environments." + it.key(),
                          "unknown environment '" + it.key() + "' (expected " + join(known) + ")");
      c.environments.push_back(parse_env(it.key(), &it.value(), "config.environments." + it.key()));
    }
  } else {
    throw ConfigError("config.environments",
                      "must be a list of names or an object (got " + show(envs) + ")");
  }
  c.regimes = read_names(j, "regimes");
  c.representations = read_names(j, "representations");
  c.train_modalities = read_names(j, "train_modalities");
  if (!j.contains("seeds")) {
    for (int64_t s = 0; s < int64_t(top.find("seeds")->default_value); ++s) c.seeds.push_back(s);
  } else if (j["seeds"].is_number()) {
    const auto n = int64_t(read("seeds", j["seeds"], "config.seeds"));
    for (int64_t s = 0; s < n; ++s) c.seeds.push_back(s);
  } else if (j["seeds"].is_array()) {
    if (j["seeds"].empty()) throw ConfigError("config.seeds", "must list at least one seed");
    for (size_t i = 0; i < j["seeds"].size(); ++i) {
      const std::string p = "config.seeds[" + std::to_string(i) + "]";
      const auto s = int64_t(read("seed", j["seeds"][i], p));
      if (std::find(c.seeds.begin(), c.seeds.end(), s) != c.seeds.end())
        throw ConfigError(p, "seed " + std::to_string(s) + " listed twice");
      c.seeds.push_back(s);
    }
  } else {
    throw ConfigError("config.seeds",
                      "must be a count or a list of seeds (got " + show(j["seeds"]) + ")");
  }
  c.eval_episodes = int64_t(top.find("eval_episodes")->default_value);
  if (j.contains("eval_episodes"))
    c.eval_episodes = int64_t(read("eval_episodes", j["eval_episodes"], "config.eval_episodes"));
  if (j.contains("robustness")) c.robustness = parse_robustness(j["robustness"], c.eval_episodes);
  return c;
}

ExperimentConfig parse_config_text(const std::string& text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // also out_of_range: a number like 2e308
    throw ConfigError("config", std::string("not valid JSON: ") + e.what());
  }
  return parse_config(j);
}

nlohmann::json ExperimentConfig::to_json() const {
  nlohmann::json j;
  j["name"] = name;
  j["seed"] = seed;
  j["regimes"] = regimes;
  j["representations"] = representations;
  j["train_modalities"] = train_modalities;
  j["seeds"] = seeds;
  j["eval_episodes"] = eval_episodes;
  if (robustness.enabled()) j["robustness"] = robustness.to_json();
  nlohmann::json envs = nlohmann::json::object();
  for (const auto& e : environments) {
    nlohmann::json ej;
    ej["algorithms"] = e.algorithms;
    ej["dataset"] = params_json(e.dataset);
    ej["vae"] = params_json(e.vae);
    ej["gw"] = params_json(e.gw);
    ej["avae"] = params_json(e.avae);
    for (const auto& [a, p] : e.algorithm_params) ej[a] = params_json(p);
    envs[e.name] = ej;
  }
  j["environments"] = envs;
  return j;
}

}  // namespace gwrl::experiment
