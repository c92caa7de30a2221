// The rows of the run store: experiments, their stages, metric points, artifacts and
// result rows. Plain structs; times are Unix seconds (0 = not yet).
#pragma once

#include <cstdint>
#include <string>

namespace gwrl::store {

// Experiment status: pending -> running -> done | failed | cancelled.
// Stage status: pending -> running -> done | failed | cancelled; a stage whose input
// failed becomes "blocked". Stages left "running" by a dead process go back to pending.
// Whether an experiment in `status` has ended (done, failed or cancelled): its record no
// longer changes until it is started again.
inline bool experiment_ended(const std::string& status) {
  return status == "done" || status == "failed" || status == "cancelled";
}

struct ExperimentRecord {
  int64_t id = 0;
  std::string name;
  std::string config;       // the validated, canonical JSON config
  std::string config_hash;  // sha256 of `config`
  std::string status = "pending";
  double created_at = 0, started_at = 0, finished_at = 0;
  std::string error;
  int64_t owner_pid = 0;    // the process running it, 0 when none
  double heartbeat_at = 0;  // refreshed by that process while it runs
  std::string executor;     // JSON executor block it last ran with; '' never chosen
};

struct StageRecord {
  int64_t id = 0;
  int64_t experiment_id = 0;
  std::string key;     // unique within the experiment, e.g. "policy/simple-shapes/gw/low/v/ppo/s0"
  std::string kind;    // dataset, vae, gw, avae, policy, random, eval, report
  std::string hash;    // config hash: identical hash => identical output (the cache key)
  std::string config;  // JSON of the stage's own settings
  std::string deps;    // JSON object {role: stage key}
  std::string status = "pending";
  double progress = 0;  // 0..1
  double started_at = 0, finished_at = 0;
  std::string error;
  int64_t attempts = 0;  // how many times it started executing
  bool cached = false;   // finished by reusing an earlier stage's output
  std::string dir;       // output directory, relative to the data directory
  std::string job;       // its batch job when not run by the controller: "slurm 123 RUNNING"
};

struct MetricPoint {
  int64_t id = 0;  // increasing; pass the last one seen as `since` to get only newer points
  int64_t stage_id = 0;
  int64_t step = 0;
  std::string name;
  double value = 0;
  double time = 0;
};

struct ArtifactRecord {
  int64_t id = 0;
  int64_t stage_id = 0;
  std::string name;  // path inside the stage directory, e.g. "reconstructions.png"
  std::string path;  // relative to the data directory
  int64_t size = 0;
  std::string sha256;
};

struct ResultRow {
  int64_t id = 0;
  int64_t experiment_id = 0;
  int64_t stage_id = 0;  // the eval stage that produced it
  std::string env, regime, model, algorithm;
  int64_t seed = 0;
  std::string train_modality, test_modality;
  int64_t episodes = 0;
  double mean_return = 0, random_return = 0, normalised_return = 0;
  // A failing-sensor row (rl/sensor.h): the setting ("switch", "flicker", ...) and its
  // k, p or s; empty for the paper's in-modality and cross-modal rows.
  std::string sensor;
  double level = 0;
};

struct StageRun {
  int64_t id = 0;
  int64_t stage_id = 0;
  int64_t pid = 0;
  double started_at = 0, finished_at = 0;
  std::string outcome;  // done, failed, cancelled, or empty while running / after a crash
};

struct CacheEntry {
  std::string hash, kind, dir;
  double created_at = 0;
};

}  // namespace gwrl::store
