// How the runner has a ready stage's work done. Without a launcher it runs the stage's
// executor on one of its own threads; a launcher (the Slurm one: slurm_launcher.h) does
// it elsewhere. Either way the work lands in the stage's partial directory, sealed with
// results.json and manifest.json (stage_files.h); the runner then moves it into place and
// records it, so the run store has one writer whatever runs the stages.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "experiment/stage_context.h"
#include "store/records.h"

namespace gwrl::experiment {

struct StageOutput {
  nlohmann::json manifest;                // of the sealed partial directory
  std::vector<store::ResultRow> results;  // eval stages' rows
};

// Where a stage runs, for the store and the dashboard: "slurm 123 RUNNING"; empty: here.
using JobStateSink = std::function<void(const std::string& job)>;

class StageLauncher {
 public:
  virtual ~StageLauncher() = default;
  virtual std::string name() const = 0;  // "slurm"
  // Does the stage's work into ctx.out_dir and seals it; reports progress and metrics
  // through ctx. Throws StageCancelled when ctx.cancelled() (`user_cancelled()` tells an
  // experiment's cancel, which ends the work, from this process stopping, which may
  // leave it running for the next controller to re-attach), std::exception with the
  // reason when it fails.
  virtual StageOutput run(StageContext& ctx, const std::function<bool()>& user_cancelled,
                          const JobStateSink& job_state) = 0;
};

}  // namespace gwrl::experiment
