// Expansion of an experiment config into its stage DAG:
//   dataset -> vae -> {gw, gw_nocycle, clip} per regime;  dataset -> avae per regime;
//   -> policy per representation x training modality x algorithm x seed
//   -> eval of each policy on its own modality (and the other one for multimodal models)
//   -> robust: the same policy under failing sensors, when the config has a robustness block
//   -> report (result tables and figures).
// Each stage's hash is the sha256 of the canonical JSON of its kind, code version, own
// settings and its inputs' hashes, so equal hashes mean equal outputs (the cache key).
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "experiment/config.h"

namespace gwrl::experiment {

struct StageSpec {
  std::string key;   // unique in the experiment: "gw/simple-shapes/gw_nocycle/low"
  std::string kind;  // dataset, vae, gw, avae, random, policy, eval, report
  nlohmann::json config;
  std::map<std::string, std::string> deps;  // role -> key of the stage it reads
  std::string hash;                         // 20 hex digits
};

// In dependency order (every stage after its inputs).
std::vector<StageSpec> expand_stages(const ExperimentConfig& config);

// The failing-sensor conditions of one policy's robust stage (fused ones need a multimodal
// representation): [{"setting", "level"}], in the block's order, each setting at each value
// of its grid.
nlohmann::json robustness_conditions(const RobustnessConfig& r, bool unimodal);

// The version of each stage kind's executor; bump it when an executor's output changes
// so that stale cache entries are not reused.
int stage_code_version(const std::string& kind);

// Stage output directory name relative to the data dir: "cache/<kind>-<hash>".
std::string stage_dir(const std::string& kind, const std::string& hash);
// Appended to stage_dir while the stage runs (its checkpoints); renamed away when done.
inline constexpr char kPartialSuffix[] = ".partial";

// Ordering preference when several stages are ready: later pipeline stages first, so
// results appear early and checkpoints do not pile up.
int stage_priority(const std::string& kind);

}  // namespace gwrl::experiment
