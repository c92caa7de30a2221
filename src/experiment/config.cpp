// Parsing and validation of experiment configs (see config.h). Every accepted setting is
// declared once in the tables below with its range and per-environment default.
#include "experiment/config.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace gwrl::experiment {
namespace {

struct ParamSpec {
  const char* name;
  double shapes_default, factory_default;
  double min, max;
  bool integer;
};

// Defaults are moderate sizes for this 2-core machine; the paper's sizes are the `paper`
// preset. Names match the adapters in executors.cpp.
const std::map<std::string, std::vector<ParamSpec>>& param_specs() {
  static const std::map<std::string, std::vector<ParamSpec>> specs = {
      {"dataset",
       {{"size", 20000, 20000, 16, 1e7, true},
        {"held_out", 1000, 1000, 0, 1e6, true}}},
      {"vae",
       {{"width", 64, 64, 4, 4096, true},
        {"latent", 12, 10, 1, 512, true},
        {"beta", 0.1, 0.1, 0, 100, false},
        {"steps", 4000, 4000, 1, 1e8, true},
        {"batch_size", 64, 64, 1, 65536, true},
        {"lr", 1e-3, 1e-3, 1e-7, 1, false}}},
      {"gw",
       {{"hidden", 128, 512, 1, 65536, true},
        {"layers", 3, 5, 1, 64, true},
        {"size", 12, 12, 1, 4096, true},
        {"steps", 3000, 3000, 1, 1e8, true},
        {"batch_size", 256, 256, 1, 65536, true},
        {"lr", 3e-3, 3e-3, 1e-7, 1, false},
        {"cosine_lr", 1, 1, 0, 1, true},          // 1: lr annealed to 0 (models::GwConfig)
        {"cycle_warmup", 0.5, 0.5, 0, 1, false},
        // gamma = theta of the full GW per regime: the paper's, but 5 instead of 10 in Simple
        // Shapes' low regime (models::gw_preset says why; the `paper` preset sets 10).
        {"cycles_full", 5, 1, 0, 1e6, false},
        {"cycles_low", 5, 5, 0, 1e6, false}}},
      {"avae",
       {{"width", 64, 64, 4, 4096, true},
        {"latent", 12, 40, 1, 512, true},
        {"hidden", 128, 512, 1, 65536, true},
        {"beta", 0.1, 0.1, 0, 100, false},
        {"lambda", 1, 1, 0, 1e6, false},
        {"steps", 4000, 4000, 1, 1e8, true},
        {"batch_size", 64, 64, 1, 65536, true},
        {"lr", 1e-3, 1e-3, 1e-7, 1, false}}},
      {"ppo",
       {{"timesteps", 200000, 200000, 1, 1e10, true},
        {"n_steps", 2048, 2048, 1, 1e7, true},
        {"batch_size", 64, 64, 1, 1e7, true},
        {"epochs", 10, 10, 1, 1000, true},
        {"lr", 3e-4, 3e-4, 1e-8, 1, false},
        {"gamma", 0.99, 0.99, 0, 1, false},
        {"gae_lambda", 0.95, 0.95, 0, 1, false},
        {"clip", 0.2, 0.2, 0, 10, false},
        {"ent_coef", 0, 0, 0, 10, false},
        {"vf_coef", 0.5, 0.5, 0, 100, false},
        {"max_grad_norm", 0.5, 0.5, 0, 1e6, false},
        {"n_envs", 1, 1, 1, 1024, true}}},
      {"a2c",
       {{"timesteps", 200000, 200000, 1, 1e10, true},
        {"n_steps", 5, 5, 1, 1e7, true},
        {"lr", 7e-4, 7e-4, 1e-8, 1, false},
        {"gamma", 0.99, 0.99, 0, 1, false},
        {"gae_lambda", 1, 1, 0, 1, false},
        {"ent_coef", 0, 0, 0, 10, false},
        {"vf_coef", 0.5, 0.5, 0, 100, false},
        {"max_grad_norm", 0.5, 0.5, 0, 1e6, false},
        {"n_envs", 1, 1, 1, 1024, true}}},
  };
  return specs;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s;
}

std::string show(const nlohmann::json& j) {
  std::string s = j.dump();
  return s.size() > 40 ? s.substr(0, 37) + "..." : s;
}

void check_keys(const nlohmann::json& obj, const std::string& path,
                const std::vector<std::string>& allowed) {
  for (auto it = obj.begin(); it != obj.end(); ++it)
    if (std::find(allowed.begin(), allowed.end(), it.key()) == allowed.end())
      throw ConfigError(path + "." + it.key(), "unknown field (expected one of " + join(allowed) + ")");
}

const nlohmann::json& require_object(const nlohmann::json& j, const std::string& path) {
  if (!j.is_object()) throw ConfigError(path, "must be an object (got " + show(j) + ")");
  return j;
}

// A list of distinct names from `allowed`; `what` names one entry in messages.
std::vector<std::string> name_list(const nlohmann::json& j, const std::string& path,
                                   const std::string& what, const std::vector<std::string>& allowed) {
  if (!j.is_array()) throw ConfigError(path, "must be a list of " + what + "s (got " + show(j) + ")");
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

double number(const nlohmann::json& j, const std::string& path, double min, double max, bool integer) {
  if (!j.is_number()) throw ConfigError(path, "must be a number (got " + show(j) + ")");
  const double v = j.get<double>();
  if (integer && v != std::floor(v))
    throw ConfigError(path, "must be an integer (got " + show(j) + ")");
  if (!(v >= min && v <= max)) {
    std::ostringstream os;
    os << "must be in [" << min << ", " << max << "] (got " << show(j) << ")";
    throw ConfigError(path, os.str());
  }
  return v;
}

Params parse_params(const nlohmann::json* j, const std::string& path, const std::string& family,
                    bool factory) {
  const auto& specs = param_specs().at(family);
  Params p;
  for (const auto& s : specs) p[s.name] = factory ? s.factory_default : s.shapes_default;
  if (!j) return p;
  require_object(*j, path);
  std::vector<std::string> names;
  for (const auto& s : specs) names.push_back(s.name);
  check_keys(*j, path, names);
  for (const auto& s : specs)
    if (j->contains(s.name)) p[s.name] = number((*j)[s.name], path + "." + s.name, s.min, s.max, s.integer);
  return p;
}

nlohmann::json params_json(const Params& p) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [k, v] : p) {
    if (v == std::floor(v) && std::fabs(v) < 9e15) j[k] = int64_t(v);
    else j[k] = v;
  }
  return j;
}

EnvConfig parse_env(const std::string& name, const nlohmann::json* j, const std::string& path) {
  EnvConfig e;
  e.name = name;
  const bool factory = name == "factory";
  e.algorithms = {"ppo"};
  if (j) {
    require_object(*j, path);
    check_keys(*j, path, {"algorithms", "dataset", "vae", "gw", "avae", "ppo", "a2c"});
    if (j->contains("algorithms"))
      e.algorithms = name_list((*j)["algorithms"], path + ".algorithms", "algorithm", known_algorithms());
  }
  auto sub = [&](const char* key) -> const nlohmann::json* {
    return j && j->contains(key) ? &(*j)[key] : nullptr;
  };
  e.dataset = parse_params(sub("dataset"), path + ".dataset", "dataset", factory);
  e.vae = parse_params(sub("vae"), path + ".vae", "vae", factory);
  e.gw = parse_params(sub("gw"), path + ".gw", "gw", factory);
  e.avae = parse_params(sub("avae"), path + ".avae", "avae", factory);
  for (const auto& a : e.algorithms) e.algorithm_params[a] = parse_params(sub(a.c_str()), path + "." + a, a, factory);
  for (const auto& a : known_algorithms())
    if (sub(a.c_str()) && !e.algorithm_params.count(a))
      throw ConfigError(path + "." + a, "settings for algorithm '" + a + "', which is not in " + path + ".algorithms");
  return e;
}

}  // namespace

ConfigError::ConfigError(std::string f, std::string m)
    : std::invalid_argument(f + ": " + m), field(std::move(f)), message(std::move(m)) {}

const std::vector<std::string>& known_environments() {
  static const std::vector<std::string> v = {"simple-shapes", "factory"};
  return v;
}
const std::vector<std::string>& known_regimes() {
  static const std::vector<std::string> v = {"full", "low"};
  return v;
}
const std::vector<std::string>& known_representations() {
  static const std::vector<std::string> v = {"attr", "v", "gw", "gw_nocycle", "clip", "avae"};
  return v;
}
const std::vector<std::string>& known_algorithms() {
  static const std::vector<std::string> v = {"ppo", "a2c"};
  return v;
}
bool is_unimodal(const std::string& r) { return r == "attr" || r == "v"; }

int64_t EnvConfig::param_int(const Params& p, const std::string& key) const {
  return int64_t(std::llround(p.at(key)));
}

const EnvConfig& ExperimentConfig::env(const std::string& n) const {
  for (const auto& e : environments)
    if (e.name == n) return e;
  throw std::out_of_range("environment '" + n + "' is not in this experiment");
}

ExperimentConfig parse_config(const nlohmann::json& j) {
  require_object(j, "config");
  check_keys(j, "config", {"name", "seed", "environments", "regimes", "representations",
                           "train_modalities", "seeds", "eval_episodes"});
  ExperimentConfig c;
  c.name = "experiment";
  if (j.contains("name")) {
    if (!j["name"].is_string() || j["name"].get<std::string>().empty())
      throw ConfigError("config.name", "must be a non-empty string (got " + show(j["name"]) + ")");
    c.name = j["name"].get<std::string>();
  }
  if (j.contains("seed")) c.seed = uint64_t(number(j["seed"], "config.seed", 0, 9e15, true));
  if (!j.contains("environments")) throw ConfigError("config.environments", "missing (name at least one environment)");
  const auto& envs = j["environments"];
  if (envs.is_array()) {
    for (const auto& n : name_list(envs, "config.environments", "environment", known_environments()))
      c.environments.push_back(parse_env(n, nullptr, "config.environments." + n));
  } else if (envs.is_object()) {
    if (envs.empty()) throw ConfigError("config.environments", "must name at least one environment");
    for (auto it = envs.begin(); it != envs.end(); ++it) {
      const auto& known = known_environments();
      if (std::find(known.begin(), known.end(), it.key()) == known.end())
        throw ConfigError("config.environments." + it.key(),
                          "unknown environment '" + it.key() + "' (expected " + join(known) + ")");
      c.environments.push_back(parse_env(it.key(), &it.value(), "config.environments." + it.key()));
    }
  } else {
    throw ConfigError("config.environments", "must be a list of names or an object (got " + show(envs) + ")");
  }
  c.regimes = j.contains("regimes") ? name_list(j["regimes"], "config.regimes", "regime", known_regimes())
                                    : known_regimes();
  c.representations = j.contains("representations")
                          ? name_list(j["representations"], "config.representations", "representation",
                                      known_representations())
                          : known_representations();
  c.train_modalities = j.contains("train_modalities")
                           ? name_list(j["train_modalities"], "config.train_modalities", "modality", {"attr", "v"})
                           : std::vector<std::string>{"attr", "v"};
  if (!j.contains("seeds")) {
    c.seeds = {0, 1, 2, 3, 4};
  } else if (j["seeds"].is_number()) {
    const auto n = int64_t(number(j["seeds"], "config.seeds", 1, 1000, true));
    for (int64_t s = 0; s < n; ++s) c.seeds.push_back(s);
  } else if (j["seeds"].is_array()) {
    if (j["seeds"].empty()) throw ConfigError("config.seeds", "must list at least one seed");
    for (size_t i = 0; i < j["seeds"].size(); ++i) {
      const std::string p = "config.seeds[" + std::to_string(i) + "]";
      const auto s = int64_t(number(j["seeds"][i], p, 0, 9e15, true));
      if (std::find(c.seeds.begin(), c.seeds.end(), s) != c.seeds.end())
        throw ConfigError(p, "seed " + std::to_string(s) + " listed twice");
      c.seeds.push_back(s);
    }
  } else {
    throw ConfigError("config.seeds", "must be a count or a list of seeds (got " + show(j["seeds"]) + ")");
  }
  if (j.contains("eval_episodes"))
    c.eval_episodes = int64_t(number(j["eval_episodes"], "config.eval_episodes", 1, 1e7, true));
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
