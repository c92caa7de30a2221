// Launch form <-> pipeline config (see launch_form.h).
#include "server/launch_form.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>

#include "envs/env_spec.h"
#include "experiment/config.h"
#include "experiment/executor_options.h"
#include "experiment/presets.h"
#include "rl/sensor.h"
#include "server/api_backend.h"

namespace gwrl::server {
namespace {

const std::vector<std::string>& families = experiment::families();
const std::vector<std::string> list_keys = {"environments", "regimes", "representations",
                                            "train_modalities", "algorithms"};

struct NumberField {
  std::string key, label;
  double min, max;
  std::string hint;
};

json canonical(const json& config) { return experiment::parse_config(config).to_json(); }

// The pipeline's defaults of every family, for fields a preset leaves out.
const json& default_env() {
  static const json d = canonical(
      {{"environments",
        {{"simple-shapes", {{"algorithms", {"ppo", "a2c"}}}}}}})["environments"]["simple-shapes"];
  return d;
}

// A family's setting as a form field: its range and help from the family's settings table.
NumberField setting_field(const std::string& family, const std::string& name,
                          const std::string& label, const std::string& hint) {
  const Setting* s = (family == "experiment" ? experiment::experiment_settings()
                                             : experiment::family_settings(family))
                         .find(name);
  if (!s) throw std::logic_error("launch form: no setting " + family + "." + name);
  return {family == "experiment" ? name : family + "." + name, label, s->min, s->max,
          hint.empty() ? s->help : hint + ": " + s->help};
}

// The experiment table's switches (models_per_seed): the form shows them under "All
// settings" and a request with a preset may set them.
std::vector<std::string> experiment_switches() {
  std::vector<std::string> names;
  for (const auto& s : experiment::experiment_settings().settings())
    if (s.type == Setting::Type::kBool) names.push_back(s.name);
  return names;
}

// Seeds, evaluation episodes, dataset size and each family's training budget, under the
// name the pipeline uses for it (steps, epochs or timesteps).
const std::vector<NumberField>& number_fields() {
  static const std::vector<NumberField> fields = [] {
    std::vector<NumberField> f = {
        setting_field("experiment", "seeds", "Policy seeds", ""),
        setting_field("experiment", "eval_episodes", "Evaluation episodes", ""),
        setting_field("dataset", "size", "Dataset size", "")};
    const std::vector<std::pair<std::string, std::string>> budgets = {
        {"vae", "VAE"}, {"gw", "GW"}, {"avae", "AVAE"}, {"ppo", "PPO"}, {"a2c", "A2C"}};
    for (const auto& [family, label] : budgets)
      for (const char* param : {"timesteps", "steps", "epochs"})
        if (experiment::family_settings(family).find(param)) {
          f.push_back(setting_field(family, param, label + " " + param,
                                    family == "gw" ? "GW, GW w/o cycles and CLIP-like" : ""));
          break;
        }
    return f;
  }();
  return fields;
}

// Every family's settings table, for the dashboard and scripts (GET /api/options).
json settings_tables() {
  json out = json::object();
  out["experiment"] = experiment::experiment_settings().describe(experiment::known_environments());
  for (const auto& family : experiment::families())
    out[family] = experiment::family_settings(family).describe(experiment::known_environments());
  // The robustness block's episodes and grids: a grid is a list of values of the type and
  // range shown ("list": true), by default the table's grid (the form itself offers the
  // block's settings as a choice, so they are left out here).
  json robustness = json::array();
  for (json s : rl::robustness_settings().describe(experiment::known_environments())) {
    if (s["name"] == "settings") continue;
    if (s["type"] == "int_list" || s["type"] == "number_list") {
      s["type"] = s["type"] == "int_list" ? "int" : "number";
      s["list"] = true;
      s.erase("defaults");
      s.erase("distinct");
    }
    robustness.push_back(s);
  }
  out["robustness"] = robustness;
  return out;
}

const std::map<std::string, std::string>& labels() {
  static const std::map<std::string, std::string> l = {{"attr", "attr (unimodal)"},
                                                       {"v", "v (unimodal)"},
                                                       {"gw", "GW"},
                                                       {"gw_nocycle", "GW w/o cycles"},
                                                       {"clip", "CLIP-like"},
                                                       {"avae", "AVAE"},
                                                       {"full", "full"},
                                                       {"low", "low"},
                                                       {"ppo", "PPO"},
                                                       {"a2c", "A2C"}};
  return l;
}

// Each environment's facts (envs::EnvSpec), for the dashboard's labels and episode view.
json environments() {
  json out = json::array();
  for (const auto& s : envs::env_specs())
    out.push_back({{"id", s.name},
                   {"label", s.label},
                   {"image_size", s.image_size},
                   {"attributes", s.attr_names},
                   {"attr_classes", s.attr_classes},
                   {"discrete_actions", s.discrete_actions},
                   {"actions", s.action_labels},
                   {"max_steps", s.max_steps},
                   {"low_paired_fraction", s.low_paired_fraction}});
  return out;
}

// "low: Simple Shapes 1/100 paired, Factory 1/4"
std::string low_regime_hint() {
  std::string hint;
  for (const auto& s : envs::env_specs()) {
    const std::string share = "1/" + std::to_string(std::lround(1.0 / s.low_paired_fraction));
    hint +=
        hint.empty() ? "low: " + s.label + " " + share + " paired" : ", " + s.label + " " + share;
  }
  return hint;
}

json labelled(const std::vector<std::string>& ids) {
  json out = json::array();
  for (const auto& id : ids) {
    const auto it = labels().find(id);
    out.push_back({{"id", id}, {"label", it == labels().end() ? id : it->second}});
  }
  return out;
}

const std::map<std::string, std::string>& descriptions() {
  static const std::map<std::string, std::string> d = {
      {"quick", "Simple Shapes only, small models: about 19 minutes on 2 cores"},
      {"standard", "both environments, moderate sizes, failing sensors: about 3.5 h on 2 cores"},
      {"paper", "the paper's data and model sizes: days on 2 cores"},
      {"smoke", "a few seconds: checks the machinery, results mean nothing"}};
  return d;
}

// A preset seen through the form: its lists, counts and budgets.
json form_values(const json& preset) {
  const json c = canonical(preset);
  json v;
  v["environments"] = json::array();
  std::vector<std::string> algorithms;
  for (const auto& [name, env] : c["environments"].items()) {
    v["environments"].push_back(name);
    for (const auto& a : env["algorithms"])
      if (std::find(algorithms.begin(), algorithms.end(), a) == algorithms.end())
        algorithms.push_back(a);
  }
  v["algorithms"] = algorithms;
  for (const char* key : {"regimes", "representations", "train_modalities"}) v[key] = c[key];
  v["seeds"] = c["seeds"].size();
  v["eval_episodes"] = c["eval_episodes"];
  // The preset's failing-sensor settings, its grids and episodes (the form's placeholders).
  v["robustness"] = c.contains("robustness") ? c["robustness"] : json{{"settings", json::array()}};
  for (const auto& f : number_fields()) {
    const std::string& key = f.key;
    const auto dot = key.find('.');
    if (dot == std::string::npos) continue;
    const std::string family = key.substr(0, dot), param = key.substr(dot + 1);
    json value = default_env()[family][param];
    for (const auto& [name, env] : c["environments"].items())
      if (env.contains(family)) {
        value = env[family][param];
        break;
      }
    v[family][param] = value;
  }
  return v;
}

bool is_string_list(const json& j) {
  return j.is_array() &&
         std::all_of(j.begin(), j.end(), [](const json& x) { return x.is_string(); });
}

bool same_names(json a, json b) {
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  return a == b;
}

// The form's failing-sensor block over the preset's: "settings" (none turns it off; the
// grids of settings left out are dropped, the others keep the preset's values), and any
// field of the robustness settings table given (a grid, episodes) replaces the preset's.
// Values are left to the config's validation, whose errors name the JSON path
// (config.robustness.flicker[1]), as the form's fields are named.
void apply_robustness(json& config, const json& r, const json& shown) {
  const std::string path = "config.robustness";
  const SettingTable& table = rl::robustness_settings();
  if (!r.is_object() || !r.contains("settings") || !is_string_list(r["settings"])) {
    std::vector<std::string> others = table.names();
    others.erase(std::remove(others.begin(), others.end(), "settings"), others.end());
    throw ApiError(
        400, path + ": must be {\"settings\": [names], and grids of " + join_names(others) + "}",
        path);
  }
  const json& chosen = r["settings"];
  json grids = r;  // the request's fields but its choice of settings
  grids.erase("settings");
  for (const auto& [key, value] : grids.items())
    if (!table.find(key))
      throw ApiError(
          400,
          path + "." + key + ": unknown field (expected one of " + join_names(table.names()) + ")",
          path + "." + key);
  json block = config.value("robustness", json::object());
  if (chosen.empty()) {
    if (!grids.empty())
      throw ApiError(
          400,
          path + "." + grids.begin().key() + ": given, but no failing-sensor setting is chosen",
          path + "." + grids.begin().key());
    config.erase("robustness");
    return;
  }
  if (!same_names(chosen, shown["robustness"]["settings"])) {
    block["settings"] = chosen;
    const auto& known = rl::sensor_setting_names();
    for (const char* grid : {"switch_steps", "flicker", "noise"}) {
      // Unknown names are left to the config's validation, which names the field.
      const bool used = std::any_of(chosen.begin(), chosen.end(), [&](const json& s) {
        return std::count(known.begin(), known.end(), s.get<std::string>()) &&
               rl::robustness_grid_of(s.get<std::string>()) == grid;
      });
      if (!used) block.erase(grid);
    }
  }
  block.update(grids);
  config["robustness"] = block;
}

}  // namespace

json launch_form_options() {
  json presets = json::array();
  for (const auto& name : experiment::preset_names()) {
    const auto d = descriptions().find(name);
    presets.push_back({{"name", name},
                       {"description", d == descriptions().end() ? "" : d->second},
                       {"config", form_values(experiment::preset_config(name))}});
  }
  json numbers = json::array();
  for (const auto& f : number_fields())
    numbers.push_back(
        {{"key", f.key}, {"label", f.label}, {"min", f.min}, {"max", f.max}, {"hint", f.hint}});
  json choices = {
      {{"key", "environments"}, {"label", "Environments"}, {"values", environments()}},
      {{"key", "regimes"},
       {"label", "Data regimes"},
       {"values", labelled(experiment::known_regimes())},
       {"hint", low_regime_hint()}},
      {{"key", "representations"},
       {"label", "Representations"},
       {"values", labelled(experiment::known_representations())}},
      {{"key", "train_modalities"},
       {"label", "Policies trained on"},
       {"values",
        {{{"id", "attr"}, {"label", "attributes (attr)"}}, {{"id", "v"}, {"label", "images (v)"}}}},
       {"hint", "multimodal representations; each is tested on both modalities"}},
      {{"key", "algorithms"},
       {"label", "Algorithms"},
       {"values", labelled(experiment::known_algorithms())}},
      {{"key", "robustness.settings"},
       {"label", "Failing sensors (beyond the paper)"},
       {"values", labelled(rl::sensor_setting_names())},
       {"min", 0},
       {"hint",
        "every policy also evaluated under these, on the preset's grids (docs/pipeline.md)"}}};
  return {{"environments", environments()},
          {"representations", labelled(experiment::known_representations())},
          {"unimodal_representations", {"attr", "v"}},
          {"presets", presets},
          {"choices", choices},
          {"numbers", numbers},
          {"settings", settings_tables()}};
}

json executor_form(bool slurm_found, const json& default_block) {
  const json block = default_block.is_object() ? default_block : json::object();
  return {{"slurm", slurm_found},
          {"default", block.empty() ? json{{"kind", "local"}} : block},
          {"settings", experiment::executor_settings().describe({})}};
}

json build_config(const json& request) {
  const std::string name = request.value("name", "");
  if (!request.contains("preset")) {
    if (!request.contains("config"))
      throw ApiError(400, "give a preset, a config, or both", "preset");
    json config = request["config"];
    if (!name.empty()) config["name"] = name;
    return config;
  }
  const std::string preset = request["preset"];
  json config;
  try {
    config = experiment::preset_config(preset);
  } catch (const std::invalid_argument& e) {
    throw ApiError(400, e.what(), "preset");
  }
  config["name"] = name.empty() ? preset : name;
  const json overrides = request.value("config", json::object());
  std::vector<std::string> allowed = list_keys;
  for (const char* k : {"seeds", "eval_episodes", "seed", "robustness", "executor"})
    allowed.push_back(k);
  const std::vector<std::string> switches = experiment_switches();
  allowed.insert(allowed.end(), switches.begin(), switches.end());
  allowed.insert(allowed.end(), families.begin(), families.end());
  for (const auto& [key, value] : overrides.items()) {
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw ApiError(400, "config." + key + ": unknown field (expected one of " + list + ")",
                     "config." + key);
    }
    const bool is_list = std::find(list_keys.begin(), list_keys.end(), key) != list_keys.end();
    if (is_list && !is_string_list(value))
      throw ApiError(400, "config." + key + ": must be a list of names", "config." + key);
    const bool is_family = std::find(families.begin(), families.end(), key) != families.end();
    if (is_family && !value.is_object())
      throw ApiError(400, "config." + key + ": must be an object of settings", "config." + key);
  }
  // A form value left as the preset showed it keeps the preset's per-environment values
  // (standard and paper size Factory and Simple Shapes differently).
  const json shown = form_values(config);
  json envs = config["environments"];
  if (overrides.contains("environments")) {
    if (overrides["environments"].empty())
      throw ApiError(400, "config.environments: choose at least one environment",
                     "config.environments");
    json chosen = json::object();
    for (const auto& n : overrides["environments"]) {
      const std::string env = n;
      chosen[env] = envs.is_object() && envs.contains(env) ? envs[env] : json::object();
    }
    envs = chosen;
  } else if (envs.is_array()) {
    json as_object = json::object();
    for (const auto& n : envs) as_object[n.get<std::string>()] = json::object();
    envs = as_object;
  }
  for (auto& [env, settings] : envs.items()) {
    if (overrides.contains("algorithms") &&
        !same_names(overrides["algorithms"], shown["algorithms"])) {
      settings["algorithms"] = overrides["algorithms"];
      for (const auto& a : experiment::known_algorithms())
        if (!std::count(overrides["algorithms"].begin(), overrides["algorithms"].end(), a))
          settings.erase(a);
    }
    const json algos = settings.value("algorithms", json::array({"ppo"}));
    for (const auto& family : families) {
      if (!overrides.contains(family)) continue;
      const bool algorithm = family == "ppo" || family == "a2c";
      if (algorithm && !std::count(algos.begin(), algos.end(), family)) continue;  // not run here
      for (const auto& [param, value] : overrides[family].items()) {
        const bool unchanged = shown.contains(family) && shown[family].contains(param) &&
                               shown[family][param] == value;
        if (!unchanged) settings[family][param] = value;
      }
    }
  }
  config["environments"] = envs;
  if (overrides.contains("robustness")) apply_robustness(config, overrides["robustness"], shown);
  // Where it runs, checked with the config (errors name config.executor.<field>).
  if (overrides.contains("executor")) config["executor"] = overrides["executor"];
  for (const char* key :
       {"regimes", "representations", "train_modalities", "seeds", "eval_episodes", "seed"})
    if (overrides.contains(key)) config[key] = overrides[key];
  for (const auto& key : switches)
    if (overrides.contains(key)) config[key] = overrides[key];  // checked with the config
  return config;
}

std::string form_field(const std::string& field, const json& request) {
  const std::string prefix = "config.environments.";
  if (!request.contains("preset") || field.rfind(prefix, 0) != 0) return field;
  const std::string rest = field.substr(prefix.size());  // "<env>.<family>.<param>"
  const auto dot = rest.find('.');
  if (dot == std::string::npos) return "config.environments";
  const std::string tail = rest.substr(dot + 1);
  const std::string head = tail.substr(0, tail.find_first_of(".["));
  if (head == "algorithms") return "config.algorithms";
  if (std::find(families.begin(), families.end(), head) != families.end()) return "config." + tail;
  return "config.environments";
}

std::string matching_preset(const json& config) {
  static std::mutex mutex;
  static std::map<std::string, json> presets;
  std::lock_guard lock(mutex);
  if (presets.empty())
    for (const auto& name : experiment::preset_names()) {
      json c = canonical(experiment::preset_config(name));
      c.erase("name");
      presets[name] = c;
    }
  json mine = config;
  mine.erase("name");
  for (const auto& [name, c] : presets)
    if (c == mine) return name;
  return "custom";
}

}  // namespace gwrl::server
