// Model files and training checkpoints of the representation models, on the nn checkpoint
// format (versioned, checksummed, atomic). The metadata is JSON: {"kind": "vae" | "gw" |
// "avae", "config": {...}} and, in a training checkpoint, "next_step"; the tensors are the
// module's parameters and buffers and, in a training checkpoint, the optimiser state.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "nn/module.h"
#include "nn/optim.h"

namespace gwrl::models {

void save_model_file(const std::string& path, const std::string& kind, const nlohmann::json& config,
                     nn::Module& module);
// The "config" of a model file; throws std::runtime_error if the file holds another kind.
nlohmann::json read_model_config(const std::string& path, const std::string& kind);
// Loads the tensors of a model file into `module` (names and shapes must match).
void load_model_params(const std::string& path, nn::Module& module);

// Model + optimiser + the step to resume at, so a resumed run continues bit for bit.
void save_training_checkpoint(const std::string& path, const std::string& kind,
                              const nlohmann::json& config, nn::Module& module,
                              nn::Optimizer& optimiser, int64_t next_step);
// The trainer's reader of a stored config: the config as that kind of model reads it from
// its model file (older names renamed, fields added since filled with what they were).
using StoredConfigReader = std::function<nlohmann::json(const nlohmann::json&)>;
// Restores module and optimiser and returns the step to resume at. Throws if the
// checkpoint belongs to another kind of model or was written with another config: the
// stored one, through `read_config`, must equal `config`. With `steps_may_grow` (for
// trainers in which nothing depends on the total, such as a constant learning rate), a
// config that differs only in a larger "steps" (top level or under "config") is accepted:
// the run is extended, and ends as a straight run that long.
int64_t load_training_checkpoint(const std::string& path, const std::string& kind,
                                 const nlohmann::json& config,
                                 const StoredConfigReader& read_config, nn::Module& module,
                                 nn::Optimizer& optimiser, bool steps_may_grow = false);

// A hash of every parameter and buffer value (bitwise), to tie caches to one set of weights.
uint64_t module_fingerprint(nn::Module& module);

}  // namespace gwrl::models
