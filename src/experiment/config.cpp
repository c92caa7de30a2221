// Parsing and validation of experiment configs (see config.h). Every stage setting is
// declared once, in the settings table of the library that runs the stage.
#include "experiment/config.h"

#include <algorithm>
#include <cmath>

#include "envs/dataset_settings.h"
#include "envs/env_spec.h"
#include "experiment/executor_options.h"
#include "models/model_settings.h"
#include "rl/rl_settings.h"
#include "rl/sensor.h"

namespace gwrl::experiment {
namespace {

using nlohmann::json;

// A family's numbers (a table of numeric settings) from the JSON object its table read.
Params params_of(const json& v) { return settings_numbers(v); }

json params_json(const Params& p) { return settings_json(p); }

// The settings given for algorithm `a` while `algorithms` leaves it out would be ignored:
// refused instead.
void check_algorithm_blocks(const json& j, const EnvConfig& e, const std::string& path) {
  for (const auto& a : known_algorithms())
    if (j.contains(a) && !e.algorithm_params.count(a))
      throw ConfigError(field_path(path, a), "settings for algorithm '" + a +
                                                 "', which is not in " + path + ".algorithms");
}

// A weighted VAE loss needs the environment's map of its object's pixels (env_spec.h), so
// that a config asking for it where there is none fails here, not at its VAE stage.
void check_object_weight(const EnvConfig& e, const std::string& path) {
  if (e.vae.at("object_weight") == 1.0 || envs::env_spec(e.name).maps_object_pixels) return;
  throw ConfigError(field_path(path, "vae.object_weight"),
                    "must be 1: environment '" + e.name + "' cannot tell where its object is");
}

// Items without the object in view need an environment whose object can leave it.
void check_out_of_view(const EnvConfig& e, const std::string& path) {
  if (e.dataset.at("out_of_view") == 0.0 || envs::env_spec(e.name).object_can_leave_view) return;
  throw ConfigError(field_path(path, "dataset.out_of_view"),
                    "must be 0: the object of environment '" + e.name + "' never leaves the view");
}

// One environment's object (nullptr: all defaults), read by environment_settings() over
// that environment's defaults.
EnvConfig parse_env(const std::string& name, const json* j, const std::string& path) {
  const SettingTable& table = environment_settings();
  const json v =
      j ? table.read_json(*j, path, table.defaults_json(name)) : table.defaults_json(name);
  EnvConfig e;
  e.name = name;
  e.algorithms = v.at("algorithms").get<std::vector<std::string>>();
  e.dataset = params_of(v.at("dataset"));
  e.vae = params_of(v.at("vae"));
  e.gw = params_of(v.at("gw"));
  e.avae = params_of(v.at("avae"));
  for (const auto& a : e.algorithms) e.algorithm_params[a] = params_of(v.at(a));
  if (j) check_algorithm_blocks(*j, e, path);
  check_object_weight(e, path);
  check_out_of_view(e, path);
  return e;
}

// config.robustness as robustness_settings() read it (`given`: the block as written), with
// the rules that join its fields: a grid only for the settings chosen (those left out of
// the block take the table's), at most eval_episodes episodes.
RobustnessConfig parse_robustness(const json& given, const json& v, int64_t eval_episodes) {
  const std::string path = "config.robustness";
  RobustnessConfig r;
  r.settings = v.at("settings").get<std::vector<std::string>>();
  for (const auto& s : r.settings) {
    const std::string grid = rl::robustness_grid_of(s);
    if (!grid.empty()) r.grids[grid] = v.at(grid).get<std::vector<double>>();
  }
  for (const auto& s : rl::robustness_settings().settings()) {
    const bool grid = s.type == Setting::Type::kIntList || s.type == Setting::Type::kNumberList;
    if (grid && given.contains(s.name) && !r.grids.count(s.name))
      throw ConfigError(field_path(path, s.name),
                        "a grid for settings that are not in " + path + ".settings");
  }
  for (auto& [grid, values] : r.grids) std::sort(values.begin(), values.end());
  r.episodes = v.at("episodes").get<int64_t>();
  const Setting& episodes = *rl::robustness_settings().find("episodes");
  read_number(v.at("episodes"), field_path(path, "episodes"), episodes.min, double(eval_episodes),
              true);
  return r;
}

}  // namespace

const SettingTable& experiment_settings() {
  using T = Setting::Type;
  static const SettingTable t(
      "experiment",
      {{"seed", T::kInt, 0, 9e15, 0, {}, "seeds the dataset and the representation models"},
       Setting{"seeds",
               T::kInt,
               1,
               1000,
               5,
               {},
               "policies trained per setting (seeds 0..n-1; a list in the JSON names them)"}
           .or_else(Setting::int_list("seeds", 0, 9e15, {0}, "the policy seeds").distinct_values()),
       {"eval_episodes", T::kInt, 1, 1e7, 100, {}, "per policy and test modality"},
       Setting::boolean("models_per_seed", false,
                        "one GW and AVAE per policy seed, seeded with it (the intervals then "
                        "cover the representation's training too); off: one per regime, "
                        "seeded with `seed`, under every policy seed"),
       // The lists the launch form offers as checkboxes; `environments` may also be an
       // object in the JSON (name -> its settings, environment_settings()).
       Setting::choice_list("environments", known_environments(), known_environments(),
                            "environments to run"),
       Setting::choice_list("regimes", {"full", "low"}, {"full", "low"},
                            "data regimes: every item paired, or the environment's low fraction"),
       Setting::choice_list("representations", {"attr", "v", "gw", "gw_nocycle", "clip", "avae"},
                            {"attr", "v", "gw", "gw_nocycle", "clip", "avae"},
                            "observation representations the policies are trained on"),
       Setting::choice_list("train_modalities", {"attr", "v"}, {"attr", "v"},
                            "the modalities a multimodal representation's policies are trained "
                            "on (each is tested on both)"),
       Setting::string("name", "experiment", ".+", "a non-empty name",
                       "the experiment's name (the run store and the dashboard show it)"),
       Setting::nested("robustness", rl::robustness_settings(),
                       "beyond the paper: every policy also evaluated under failing sensors "
                       "(off when the block is left out)"),
       // Where the stages run: checked with the config, but no part of what they compute,
       // so it stays out of the canonical config and its hash (the front end reads it).
       Setting::nested("executor", executor_settings(), "where the stages run")});
  return t;
}

const SettingTable& environment_settings() {
  static const SettingTable t(
      "environment",
      {Setting::choice_list("algorithms", rl::rl_settings().find("algo")->choices, {"ppo"},
                            "the algorithms the policies are trained with"),
       Setting::nested("dataset", envs::dataset_settings(), "the dataset"),
       Setting::nested("vae", models::vae_settings(), "the VAE stage"),
       Setting::nested("gw", models::gw_settings(), "the Global Workspace stages"),
       Setting::nested("avae", models::avae_settings(), "the AVAE stage"),
       Setting::nested("ppo", rl::ppo_settings(), "PPO policies (if in algorithms)"),
       Setting::nested("a2c", rl::a2c_settings(), "A2C policies (if in algorithms)")});
  return t;
}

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
  return rl::rl_settings().find("algo")->choices;
}
bool is_unimodal(const std::string& r) { return r == "attr" || r == "v"; }

const EnvConfig& ExperimentConfig::env(const std::string& n) const {
  for (const auto& e : environments)
    if (e.name == n) return e;
  throw std::out_of_range("environment '" + n + "' is not in this experiment");
}

ExperimentConfig parse_config(const json& j) {
  const SettingTable& top = experiment_settings();
  if (!j.is_object()) throw ConfigError("config", "must be an object (got " + show_json(j) + ")");
  // `environments` as an object (name -> its settings) is read per environment below; the
  // rest by the table. Robustness and executor blocks stay out unless given.
  json rest = j;
  const json envs = j.value("environments", json());
  if (envs.is_object()) rest.erase("environments");
  json base = top.defaults_json("");
  base.erase("robustness");
  base.erase("executor");
  const json v = top.read_json(rest, "config", base);
  if (!j.contains("environments"))  // the table's default (all) is the launch form's
    throw ConfigError("config.environments", "missing (name at least one environment)");
  if (j.contains("executor")) read_executor(j["executor"], "config.executor");  // its own rules

  ExperimentConfig c;
  c.name = v.at("name");
  c.seed = v.at("seed").get<uint64_t>();
  if (envs.is_object()) {
    if (envs.empty())
      throw ConfigError("config.environments", "must name at least one environment");
    for (auto it = envs.begin(); it != envs.end(); ++it) {
      const auto& known = known_environments();
      if (std::find(known.begin(), known.end(), it.key()) == known.end())
        throw ConfigError(
            "config.environments." + it.key(),
            "unknown environment '" + it.key() + "' (expected " + join_names(known) + ")");
      c.environments.push_back(parse_env(it.key(), &it.value(), "config.environments." + it.key()));
    }
  } else {
    for (const auto& n : v.at("environments").get<std::vector<std::string>>())
      c.environments.push_back(parse_env(n, nullptr, "config.environments." + n));
  }
  c.regimes = v.at("regimes").get<std::vector<std::string>>();
  c.representations = v.at("representations").get<std::vector<std::string>>();
  c.train_modalities = v.at("train_modalities").get<std::vector<std::string>>();
  if (v.at("seeds").is_number()) {  // a count: seeds 0..n-1
    for (int64_t s = 0; s < v.at("seeds").get<int64_t>(); ++s) c.seeds.push_back(s);
  } else {
    c.seeds = v.at("seeds").get<std::vector<int64_t>>();
  }
  c.eval_episodes = v.at("eval_episodes").get<int64_t>();
  c.models_per_seed = v.at("models_per_seed").get<bool>();
  if (v.contains("robustness"))
    c.robustness = parse_robustness(j.at("robustness"), v.at("robustness"), c.eval_episodes);
  return c;
}

json parse_config_json(const std::string& text) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {  // also out_of_range: a number like 2e308
    throw ConfigError("config", std::string("not valid JSON: ") + e.what());
  }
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
  if (models_per_seed) j["models_per_seed"] = true;  // off: the canonical JSON of before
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
