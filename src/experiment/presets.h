// Named experiment configs: `quick` (Simple Shapes, minutes), `standard` (both
// environments, 3 h 28 min on 2 cores with its robustness block, docs/results.md),
// `paper` (the paper's data and model sizes), and `smoke` (a few seconds, for tests of the pipeline
// machinery).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace gwrl::experiment {

std::vector<std::string> preset_names();
// The preset's JSON config (unvalidated form; parse_config fills the defaults).
// Throws std::invalid_argument naming the known presets.
nlohmann::json preset_config(const std::string& name);

}  // namespace gwrl::experiment
