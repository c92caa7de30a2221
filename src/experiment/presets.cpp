// The named experiment configs (see presets.h). The sizes of `quick` and `standard` were
// chosen by timing the whole pipeline on the 2-core target machine (docs/pipeline.md).
#include "experiment/presets.h"

#include <stdexcept>

namespace gwrl::experiment {
namespace {

using nlohmann::json;

json standard() {
  return json::parse(R"({
    "name": "standard",
    "seed": 0,
    "environments": {
      "simple-shapes": {
        "algorithms": ["ppo", "a2c"],
        "dataset": {"size": 500000, "held_out": 2000},
        "vae": {"width": 64, "steps": 8000, "batch_size": 64},
        "gw": {"hidden": 128, "layers": 3, "steps": 20000, "batch_size": 256},
        "avae": {"width": 64, "hidden": 128, "steps": 8000, "batch_size": 64},
        "ppo": {"timesteps": 500000, "n_steps": 4096, "batch_size": 128, "epochs": 10, "gamma": 0.9},
        "a2c": {"timesteps": 500000}
      },
      "factory": {
        "algorithms": ["ppo"],
        "dataset": {"size": 20000, "held_out": 1000},
        "vae": {"width": 16, "steps": 3000, "batch_size": 32},
        "gw": {"hidden": 256, "layers": 3, "steps": 5000, "batch_size": 256},
        "avae": {"width": 16, "hidden": 256, "steps": 3000, "batch_size": 32},
        "ppo": {"timesteps": 300000, "n_steps": 4096, "batch_size": 128, "epochs": 10, "gamma": 0.9, "lr": 1e-3}
      }
    },
    "regimes": ["full", "low"],
    "representations": ["attr", "v", "gw", "gw_nocycle", "clip", "avae"],
    "train_modalities": ["attr", "v"],
    "seeds": 5,
    "eval_episodes": 100
  })");
}

// standard's Simple Shapes side with 2 seeds, PPO only and a shorter AVAE: its dataset, VAE,
// GWs and PPO policies are standard's stage for stage, so quick's headline rests on the GWs
// whose transfer standard measured, and a standard run in a quick data directory reuses them.
json quick() {
  json q = standard();
  json ss = q["environments"]["simple-shapes"];
  ss["algorithms"] = {"ppo"};
  ss.erase("a2c");
  ss["avae"]["steps"] = 4000;
  q["name"] = "quick";
  q["environments"] = {{"simple-shapes", ss}};
  q["seeds"] = 2;
  return q;
}

json paper() {
  return json::parse(R"({
    "name": "paper",
    "seed": 0,
    "environments": {
      "simple-shapes": {
        "algorithms": ["ppo", "a2c"],
        "dataset": {"size": 500000, "held_out": 10000},
        "vae": {"width": 1024, "latent": 12, "steps": 100000, "batch_size": 64},
        "gw": {"hidden": 128, "layers": 3, "steps": 100000, "batch_size": 2056, "lr": 1e-3, "cosine_lr": 0, "cycle_warmup": 0, "cycles_low": 10},
        "avae": {"width": 1024, "latent": 12, "hidden": 128, "steps": 100000, "batch_size": 64},
        "ppo": {"timesteps": 2500000, "n_steps": 4096, "batch_size": 128, "gamma": 0.9},
        "a2c": {"timesteps": 2500000}
      },
      "factory": {
        "algorithms": ["ppo"],
        "dataset": {"size": 200000, "held_out": 5000},
        "vae": {"width": 1024, "latent": 10, "steps": 100000, "batch_size": 64},
        "gw": {"hidden": 512, "layers": 5, "steps": 100000, "batch_size": 2056, "lr": 1e-3, "cosine_lr": 0, "cycle_warmup": 0},
        "avae": {"width": 1024, "latent": 40, "hidden": 512, "steps": 100000, "batch_size": 64},
        "ppo": {"timesteps": 10000000, "n_steps": 4096, "batch_size": 128, "gamma": 0.9}
      }
    },
    "regimes": ["full", "low"],
    "representations": ["attr", "v", "gw", "gw_nocycle", "clip", "avae"],
    "train_modalities": ["attr", "v"],
    "seeds": 5,
    "eval_episodes": 1000
  })");
}

json smoke() {
  return json::parse(R"({
    "name": "smoke",
    "seed": 0,
    "environments": {
      "simple-shapes": {
        "algorithms": ["ppo"],
        "dataset": {"size": 512, "held_out": 64},
        "vae": {"width": 8, "steps": 20, "batch_size": 64},
        "gw": {"hidden": 16, "layers": 1, "steps": 100, "batch_size": 64},
        "avae": {"width": 8, "hidden": 16, "steps": 20, "batch_size": 64},
        "ppo": {"timesteps": 512, "n_steps": 256, "batch_size": 64, "epochs": 2}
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
