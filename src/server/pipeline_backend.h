// The ApiBackend of `gwrl serve`: experiments in the SQLite run store under the data
// directory, run by the pipeline's job runner.
#pragma once

#include <memory>
#include <string>

#include "experiment/stage_launcher.h"
#include "server/api_backend.h"

namespace gwrl::server {

struct BackendOptions {
  std::string data_dir = "gwrl-data";
  int jobs = 0;                 // stages run at once; 0: one per core, as `gwrl run`
  bool run_experiments = true;  // false: created experiments are stored, never run (fuzzing)
  std::shared_ptr<experiment::StageLauncher> launcher;  // null: stages run in this process
};

std::unique_ptr<ApiBackend> make_pipeline_backend(const BackendOptions& options);

}  // namespace gwrl::server
