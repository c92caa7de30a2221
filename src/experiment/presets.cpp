// The named experiment configs (see presets.h), each a set of overrides over the settings
// tables: a preset names only the settings it sets to something else than the table's
// default for the environment (tests/experiment/config_test.cpp checks it), and takes the
// paper's model sizes and the authors' PPO from the presets of models and rl. The sizes of
// `quick` and `standard` were chosen by timing the whole pipeline on the 2-core target
// machine (docs/pipeline.md).
#include "experiment/presets.h"

#include <stdexcept>

#include "models/model_settings.h"
#include "rl/rl_settings.h"

namespace gwrl::experiment {
namespace {

using nlohmann::json;

// The authors' PPO (rl's authors-ppo preset) for `timesteps` steps.
json authors_ppo(int64_t timesteps) {
  json p = rl::algo_preset_overrides("authors-ppo");
  p["timesteps"] = timesteps;
  return p;
}

json standard() {
  json j = json::parse(R"({
    "name": "standard",
    "seed": 0,
    "environments": {
      "simple-shapes": {
        "algorithms": ["ppo", "a2c"],
        "dataset": {"size": 500000, "held_out": 2000},
        "vae": {"steps": 8000},
        "avae": {"steps": 8000},
        "a2c": {"timesteps": 500000}
      },
      "factory": {
        "algorithms": ["ppo"],
        "dataset": {"out_of_view": 0.25},
        "vae": {"width": 64, "latent": 32, "steps": 6000, "object_weight": 20},
        "gw": {"steps": 5000},
        "avae": {"width": 16, "steps": 3000}
      }
    },
    "regimes": ["full", "low"],
    "representations": ["attr", "v", "gw", "gw_nocycle", "clip", "avae"],
    "train_modalities": ["attr", "v"],
    "seeds": 5,
    "eval_episodes": 100,
    "robustness": {"switch_steps": [25, 50], "flicker": [0.25, 0.5], "noise": [0.1, 0.3]}
  })");
  j["environments"]["simple-shapes"]["ppo"] = authors_ppo(500000);
  j["environments"]["factory"]["ppo"] = authors_ppo(300000);
  j["environments"]["factory"]["ppo"]["lr"] = 1e-3;
  return j;
}

// standard's Simple Shapes side with 2 seeds, PPO only and a shorter AVAE (the table's
// steps): its dataset, VAE, GWs and PPO policies are standard's stage for stage, so quick's
// headline rests on the GWs whose transfer standard measured, and a standard run in a quick
// data directory reuses them.
json quick() {
  json q = standard();
  json ss = q["environments"]["simple-shapes"];
  ss["algorithms"] = {"ppo"};
  ss.erase("a2c");
  ss.erase("avae");
  q["name"] = "quick";
  q["environments"] = {{"simple-shapes", ss}};
  q["seeds"] = 2;
  return q;
}

json paper() {
  json j = json::parse(R"({
    "name": "paper",
    "seed": 0,
    "environments": {
      "simple-shapes": {
        "algorithms": ["ppo", "a2c"],
        "dataset": {"size": 500000, "held_out": 10000},
        "a2c": {"timesteps": 2500000}
      },
      "factory": {
        "algorithms": ["ppo"],
        "dataset": {"size": 200000, "held_out": 5000}
      }
    },
    "regimes": ["full", "low"],
    "representations": ["attr", "v", "gw", "gw_nocycle", "clip", "avae"],
    "train_modalities": ["attr", "v"],
    "seeds": 5,
    "eval_episodes": 1000
  })");
  for (const auto& [env, timesteps] :
       {std::pair<std::string, int64_t>{"simple-shapes", 2500000}, {"factory", 10000000}}) {
    json& e = j["environments"][env];
    for (const char* family : {"vae", "gw", "avae"})
      e[family] = models::preset_overrides(family, env, "paper");
    e["ppo"] = authors_ppo(timesteps);
  }
  return j;
}

json smoke() {
  return json::parse(R"({
    "name": "smoke",
    "seed": 0,
    "environments": {
      "simple-shapes": {
        "algorithms": ["ppo"],
        "dataset": {"size": 512, "held_out": 64},
        "vae": {"width": 8, "steps": 20},
        "gw": {"hidden": 16, "layers": 1, "steps": 100, "batch_size": 64},
        "avae": {"width": 8, "hidden": 16, "steps": 20},
        "ppo": {"timesteps": 512, "n_steps": 256, "epochs": 2}
      }
    },
    "regimes": ["full", "low"],
    "representations": ["attr", "v", "gw", "avae"],
    "train_modalities": ["attr", "v"],
    "seeds": 1,
    "eval_episodes": 3
  })");
}

}  // namespace

std::vector<std::string> preset_names() { return {"quick", "standard", "paper", "smoke"}; }

nlohmann::json preset_config(const std::string& name) {
  if (name == "quick") return quick();
  if (name == "standard") return standard();
  if (name == "paper") return paper();
  if (name == "smoke") return smoke();
  throw std::invalid_argument("unknown preset '" + name +
                              "' (expected quick, standard, paper, smoke)");
}

}  // namespace gwrl::experiment
