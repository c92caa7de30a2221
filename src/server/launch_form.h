// The dashboard's launch form on top of the pipeline's experiment configs: which fields
// the form shows (with each preset's values), how a preset plus the form's overrides
// become a pipeline config, and how a config error's field path maps back to a field.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace gwrl::server {

using json = nlohmann::json;

// GET /api/options: environments, representations, presets (with form values),
// choices and numbers (the form's fields; see docs/api.md).
json launch_form_options();

// GET /api/options "executor": where the launched experiment's stages run. `slurm`: whether
// this server found sbatch (the form then offers local or slurm); `default`: the block of
// an experiment launched without one (gwrl serve --executor ...); `settings`: the executor
// table (experiment/executor_options.h), whose fields the form shows for slurm.
json executor_form(bool slurm_found, const json& default_block);

// POST /api/experiments body -> a pipeline config (unvalidated). With a "preset", the
// optional "config" holds overrides in the form's vocabulary (environments, regimes,
// representations, train_modalities, algorithms, seeds, eval_episodes, seed, robustness,
// executor, and the families dataset/vae/gw/avae/ppo/a2c applied to every environment);
// without one,
// "config" is a complete pipeline config. Throws ApiError (400, naming the field).
json build_config(const json& request);

// A pipeline ConfigError field ("config.environments.simple-shapes.gw.steps") as the
// form field it came from ("config.gw.steps") when the request used a preset.
std::string form_field(const std::string& pipeline_field, const json& request);

// The preset whose config this canonical config is (names aside), or "custom".
std::string matching_preset(const json& canonical_config);

}  // namespace gwrl::server
