// The ApiBackend of `gwrl serve`: experiments in the SQLite run store under the data
// directory, run by the pipeline's job runner.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "server/api_backend.h"

namespace gwrl::server {

struct BackendOptions {
  std::string data_dir = "gwrl-data";
  int jobs = 0;                 // stages run here at once; 0: one per core, as `gwrl run`
  int jobs_in_flight = 256;     // stages run as Slurm jobs at once
  bool run_experiments = true;  // false: created experiments are stored, never run (fuzzing)
  // Where an experiment launched without an executor block of its own runs ({}: here;
  // experiment/executor_options.h); the launch form offers local or slurm when sbatch is
  // in PATH.
  nlohmann::json executor = nlohmann::json::object();
};

std::unique_ptr<ApiBackend> make_pipeline_backend(const BackendOptions& options);

}  // namespace gwrl::server
