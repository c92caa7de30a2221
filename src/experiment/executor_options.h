// Where an experiment's stages run, as one JSON block, declared here once and read by
// every front end: the "executor" field of an experiment config, `gwrl run --executor
// slurm --slurm-...` (which builds the same block) and the dashboard's launch form.
//   {"kind": "local"}                                      (the default: this process)
//   {"kind": "slurm", "partition": "cpu", "account": "lab", "time": "4:00:00", "mem": "8G",
//    "cpus": 1, "sbatch_args": ["--qos=normal"], "requeue_before_limit": 120,
//    "stages": {"vae": {"cpus": 16, "mem": "32G", "time": "1-00:00:00"}, "policy": {"cpus": 2}}}
// Every field is a setting of executor_settings(); errors name the JSON path
// ("config.executor.stages.vae.cpus: must be in [1, 1024] (got 0)").
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "experiment/slurm_launcher.h"
#include "util/settings.h"

namespace gwrl::experiment {

// kind, the resources of every job (cpus, mem, time, partition), account,
// requeue_before_limit, poll_seconds, grace_seconds, sbatch_args, and per stage kind its
// resources ("stages": {"vae": {"cpus": 16}}).
const SettingTable& executor_settings();

struct ExecutorChoice {
  std::string kind = "local";  // local | slurm
  SlurmOptions slurm;          // when kind is slurm (data_dir left to the caller)
};

// Validates the block at JSON path `path`; throws SettingError naming the field.
ExecutorChoice read_executor(const nlohmann::json& j, const std::string& path);

// `over`'s fields over `base`'s (a resumed experiment's stored block, a server's default);
// an `over` naming another "kind" starts afresh (a local block has none of the slurm
// fields). Not validated.
nlohmann::json overlay_executor(nlohmann::json base, const nlohmann::json& over);

}  // namespace gwrl::experiment
