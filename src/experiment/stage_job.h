// The job side of a stage run by a batch scheduler (`gwrl stage exec`): reads the spec
// its controller left in <stage>.partial/.job/, runs the stage's executor into the partial
// directory, seals it and writes the final status (the file protocol: stage_files.h). It
// never opens the run store: on a cluster the data directory is on a shared filesystem,
// where SQLite with several writers is unsafe, so the controller stays its only writer.
// SIGTERM (scancel, or the end of the time limit) stops the stage at its next check with
// status "cancelled"; SIGUSR1 (sbatch --signal=B:USR1@N, before the time limit) stops it
// the same way and requeues the job, which resumes from the stage's checkpoints.
#pragma once

#include <string>

#include "experiment/stage_context.h"

namespace gwrl::experiment {

// "KEY/HASH" (the stage key has slashes of its own; the hash is the last part) ->
// the partial directory of that stage under `data_dir`. Throws std::invalid_argument.
std::string stage_job_dir(const std::string& data_dir, const std::string& stage_ref);

// Runs the stage; returns the process exit code (0 done or requeued, 1 failed, 130
// cancelled). Installs handlers for SIGTERM, SIGINT and SIGUSR1.
int run_stage_job(const std::string& data_dir, const std::string& stage_ref,
                  const ExecutorMap& executors);

}  // namespace gwrl::experiment
