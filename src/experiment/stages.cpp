// Stage DAG expansion and hashing (see stages.h).
#include "experiment/stages.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "envs/assets.h"
#include "envs/env_spec.h"
#include "rl/sensor.h"
#include "store/sha256.h"

namespace gwrl::experiment {
namespace {

using nlohmann::json;

// GW loss coefficients (alpha tr, beta cont, gamma dcy, theta cy), docs/design.md section 5; the
// full GW's cycle weights are the env's gw settings cycles_full / cycles_low.
json gw_coefficients(const Params& gw, const std::string& variant, const std::string& regime) {
  if (variant == "gw_nocycle") return {1.0, 0.1, 0.0, 0.0};
  if (variant == "clip") return {0.0, 1.0, 0.0, 0.0};
  const double cycles = gw.at(regime == "full" ? "cycles_full" : "cycles_low");
  return {1.0, 0.1, cycles, cycles};
}

// A family's settings as a stage hashes them (SettingTable::hashed_json).
json params_json(const Params& p, const std::string& family, const std::string& env) {
  json j = json::object();
  for (const auto& [k, v] : p) j[k] = v;
  return family_settings(family).hashed_json(std::move(j), env);
}

// The sha256 of each embedded file the environment is built from (the Factory scene), by
// path: an edited shop floor is a new dataset. Environments without any leave it out, so
// their hashes stay.
json asset_digests(const std::string& env) {
  json out = json::object();
  for (const auto& path : envs::env_spec(env).assets)
    out[path] = store::sha256_hex(envs::embedded_asset(path));
  return out;
}

class Builder {
 public:
  const StageSpec& add(std::string key, std::string kind, json config,
                       std::map<std::string, std::string> deps) {
    if (index_.count(key)) throw std::logic_error("stage '" + key + "' expanded twice");
    StageSpec s{std::move(key), std::move(kind), std::move(config), std::move(deps), ""};
    json h;
    h["kind"] = s.kind;
    h["code_version"] = stage_code_version(s.kind);
    h["config"] = s.config;
    json inputs = json::object();
    for (const auto& [role, dep] : s.deps) {
      auto it = index_.find(dep);
      if (it == index_.end())
        throw std::logic_error("stage '" + s.key + "' needs unknown '" + dep + "'");
      inputs[role] = stages_[it->second].hash;
    }
    h["inputs"] = inputs;
    s.hash = store::sha256_hex(h.dump()).substr(0, 20);
    index_[s.key] = stages_.size();
    stages_.push_back(std::move(s));
    return stages_.back();
  }
  bool has(const std::string& key) const { return index_.count(key) > 0; }
  std::vector<StageSpec> take() { return std::move(stages_); }

 private:
  std::vector<StageSpec> stages_;
  std::map<std::string, size_t> index_;
};

}  // namespace

json robustness_conditions(const RobustnessConfig& r, bool unimodal) {
  json out = json::array();
  for (const auto& s : r.settings) {
    if (unimodal && (s == "fused" || s == "fused_cut")) continue;
    const std::string grid = rl::robustness_grid_of(s);
    if (grid.empty()) {
      out.push_back({{"setting", s}, {"level", 0.5}});
      continue;
    }
    for (double v : r.grids.at(grid))
      out.push_back({{"setting", s}, {"level", v == std::floor(v) ? json(int64_t(v)) : json(v)}});
  }
  return out;
}

int stage_code_version(const std::string& kind) {
  static const std::map<std::string, int> versions = {{"dataset", 1}, {"vae", 2},    {"gw", 2},
                                                      {"avae", 2},    {"random", 1}, {"policy", 1},
                                                      {"eval", 1},    {"report", 1}, {"robust", 1}};
  auto it = versions.find(kind);
  if (it == versions.end()) throw std::invalid_argument("unknown stage kind '" + kind + "'");
  return it->second;
}

std::string stage_dir(const std::string& kind, const std::string& hash) {
  return "cache/" + kind + "-" + hash;
}

int stage_priority(const std::string& kind) {
  static const std::map<std::string, int> p = {{"report", 7}, {"eval", 6},   {"robust", 6},
                                               {"policy", 5}, {"gw", 4},     {"avae", 3},
                                               {"vae", 3},    {"random", 2}, {"dataset", 1}};
  auto it = p.find(kind);
  return it == p.end() ? 0 : it->second;
}

namespace {

// The seeds the representation models are trained with: the experiment's, or with
// models_per_seed one model per policy seed.
std::vector<int64_t> model_seeds(const ExperimentConfig& c) {
  return c.models_per_seed ? c.seeds : std::vector<int64_t>{int64_t(c.seed)};
}

// The stage of the model policy seed `seed` reads: "gw/<env>/<variant>/<regime>" or
// "avae/<env>/<regime>", with "/s<seed>" when each policy seed has its own.
std::string model_stage(const ExperimentConfig& c, const std::string& env, const std::string& m,
                        const std::string& regime, int64_t seed) {
  std::string name =
      m == "avae" ? "avae/" + env + "/" + regime : "gw/" + env + "/" + m + "/" + regime;
  if (c.models_per_seed) name += "/s" + std::to_string(seed);
  return name;
}

}  // namespace

std::vector<StageSpec> expand_stages(const ExperimentConfig& c) {
  Builder b;
  std::vector<std::string> evals;
  const auto& reps = c.representations;
  const bool needs_vae =
      std::any_of(reps.begin(), reps.end(), [](auto& r) { return r != "attr" && r != "avae"; });
  for (const auto& env : c.environments) {
    const std::string e = env.name;
    // One dataset per environment: the low regime pairs a seeded subset of its items
    // (models::training_sets), so both regimes share the items and the VAE.
    json ds = params_json(env.dataset, "dataset", e);
    ds["env"] = e;
    ds["seed"] = c.seed;
    if (!envs::env_spec(e).assets.empty()) ds["assets"] = asset_digests(e);
    const std::string dataset = "dataset/" + e;
    b.add(dataset, "dataset", ds, {});
    const std::string vae = "vae/" + e;
    if (needs_vae) {
      json v = params_json(env.vae, "vae", e);
      v["env"] = e;
      v["seed"] = c.seed;
      b.add(vae, "vae", v, {{"dataset", dataset}});
    }
    const std::string random = "random/" + e;
    b.add(random, "random", {{"env", e}, {"episodes", c.eval_episodes}, {"seed", c.seed}}, {});

    // Representation models, per regime (and per policy seed with models_per_seed).
    for (const auto& regime : c.regimes) {
      const double fraction = regime == "full" ? 1.0 : env.low_paired_fraction();
      for (const auto& m : reps) {
        if (is_unimodal(m)) continue;
        json mc = m == "avae" ? params_json(env.avae, "avae", e) : params_json(env.gw, "gw", e);
        mc["env"] = e;
        mc["regime"] = regime;
        mc["paired_fraction"] = fraction;
        if (m != "avae") {
          mc["variant"] = m;
          mc["coefficients"] = gw_coefficients(env.gw, m, regime);
          // Carried by the coefficients; kept out so that they do not change other stages' hashes.
          mc.erase("cycles_full");
          mc.erase("cycles_low");
        }
        std::map<std::string, std::string> deps{{"dataset", dataset}};
        if (m != "avae") deps["vae"] = vae;  // the AVAE encodes raw images itself
        const std::string kind = m == "avae" ? "avae" : "gw";
        for (int64_t seed : model_seeds(c)) {
          mc["seed"] = seed;
          b.add(model_stage(c, e, m, regime, seed), kind, mc, deps);
        }
      }
    }

    // Policies and their evaluations.
    for (const auto& algo : env.algorithms) {
      const json ap = params_json(env.algorithm_params.at(algo), algo, e);
      for (const auto& m : reps) {
        const bool uni = is_unimodal(m);
        const std::vector<std::string> regimes = uni ? std::vector<std::string>{"all"} : c.regimes;
        const std::vector<std::string> mods =
            uni ? std::vector<std::string>{m} : c.train_modalities;
        for (const auto& regime : regimes)
          for (const auto& mod : mods)
            for (int64_t seed : c.seeds) {
              const std::string tail =
                  e + "/" + m + "/" + regime + "/" + mod + "/" + algo + "/s" + std::to_string(seed);
              std::map<std::string, std::string> deps;
              if (!uni) deps["model"] = model_stage(c, e, m, regime, seed);
              if (m != "attr" && m != "avae") deps["vae"] = vae;
              json pc = ap;
              pc["env"] = e;
              pc["representation"] = m;
              pc["regime"] = regime;
              pc["train_modality"] = mod;
              pc["algorithm"] = algo;
              pc["seed"] = seed;
              const std::string policy = "policy/" + tail;
              b.add(policy, "policy", pc, deps);

              json ec = {{"env", e},
                         {"representation", m},
                         {"regime", regime},
                         {"train_modality", mod},
                         {"algorithm", algo},
                         {"seed", seed},
                         {"episodes", c.eval_episodes},
                         {"eval_seed", c.seed}};
              ec["test_modalities"] = uni ? json{mod} : json{"attr", "v"};
              auto edeps = deps;
              edeps["policy"] = policy;
              edeps["random"] = random;
              const std::string eval = "eval/" + tail;
              b.add(eval, "eval", ec, edeps);
              evals.push_back(eval);
              if (!c.robustness.enabled()) continue;
              json rc = ec;
              rc.erase("test_modalities");
              rc["episodes"] = c.robustness.episodes ? c.robustness.episodes : c.eval_episodes;
              rc["conditions"] = robustness_conditions(c.robustness, uni);
              if (rc["conditions"].empty()) continue;
              const std::string robust = "robust/" + tail;
              b.add(robust, "robust", rc, edeps);
              evals.push_back(robust);
            }
      }
    }
  }
  std::map<std::string, std::string> report_deps;
  for (size_t i = 0; i < evals.size(); ++i) report_deps["eval" + std::to_string(i)] = evals[i];
  b.add("report", "report", {{"figures", true}}, report_deps);
  return b.take();
}

}  // namespace gwrl::experiment
