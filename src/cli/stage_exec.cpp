// `gwrl stage exec`: internal; one stage of an experiment, as a batch job runs it on a
// cluster node (experiment/stage_job.h). Its controller submitted it: gwrl run
// --executor slurm, or gwrl serve.
#include "cli/command.h"
#include "experiment/executors.h"
#include "experiment/stage_job.h"
#include "util/args.h"

namespace gwrl::cli {
namespace {

int stage_exec(const std::vector<std::string>& argv) {
  ArgParser args("gwrl stage exec",
                 "Internal: run one stage into its partial directory, from the spec its "
                 "controller wrote there (the command a Slurm job runs).");
  args.option("data", "", "the shared data directory", true)
      .option("stage", "", "KEY/HASH of the stage", true);
  if (!args.parse(argv)) return 0;
  try {
    experiment::stage_job_dir(args.get("data"), args.get("stage"));
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("gwrl stage exec: ") + e.what());
  }
  return experiment::run_stage_job(args.get("data"), args.get("stage"),
                                   experiment::default_executors());
}

const CommandRegistrar reg({"stage exec",
                            "internal: run one stage of an experiment (what a Slurm job runs)",
                            stage_exec});

}  // namespace
}  // namespace gwrl::cli
