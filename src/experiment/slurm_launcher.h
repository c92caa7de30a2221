// Stages as Slurm batch jobs. The controller (gwrl run or gwrl serve) keeps scheduling;
// for each ready stage it writes the stage's spec into <stage>.partial/.job/ and submits
// a job that runs `gwrl stage exec` on the shared data directory (stage_job.h). The job
// writes outputs, metrics, progress and a final status there (stage_files.h); the
// controller polls squeue and those files, imports the metrics and progress into the run
// store and hands the sealed directory back to the runner, which adopts it.
// Faults: a job that fails, is cancelled (scancel) or hits its time limit fails its stage
// with Slurm's state; a controller that restarts finds its jobs by name and comment
// (gwrl-<kind>-<hash>, "gwrl <data dir>") and waits for them instead of submitting again,
// and adopts what finished while no controller was watching.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "experiment/stage_launcher.h"

namespace gwrl::experiment {

// What a stage kind's jobs ask for; empty or 0 fields take the general ones.
struct SlurmResources {
  int cpus = 0;           // --cpus-per-task (the stage's threads)
  std::string mem;        // --mem, e.g. "4G"
  std::string time;       // --time, e.g. "2:00:00"
  std::string partition;  // --partition
};

struct SlurmOptions {
  std::string data_dir;     // shared by the nodes; made absolute
  std::string gwrl_binary;  // what the jobs run; default: this executable
  SlurmResources defaults{1, "", "", ""};
  std::map<std::string, SlurmResources> per_kind;  // stage kind -> overrides
  std::string account;                             // --account
  std::vector<std::string> extra_args;             // passed to sbatch as they are
  // Seconds before the time limit at which a job is signalled to checkpoint and requeue
  // itself (--signal=B:USR1@N); 0: no requeue, the limit fails the stage.
  int requeue_before_limit = 120;
  double poll_seconds = 2;    // squeue and status-file polling interval
  double grace_seconds = 10;  // wait for a status file after Slurm says a job ended (NFS)
  // Stages of an array kind (array_kind) that become ready within this many seconds of
  // each other go out as one job array; 0: one job per stage.
  double array_window = 1;
  int array_throttle = 0;  // at most this many tasks of an array run at once (%N); 0: no cap
};

// The stage kinds submitted as job arrays: many independent stages of one kind become
// ready together (the policies once their models are done, then their evaluations).
bool array_kind(const std::string& kind);
inline constexpr size_t kMaxArrayTasks = 1000;  // Slurm's default MaxArraySize is 1001

// The sbatch arguments of one stage's job (without the script), for tests and docs.
std::vector<std::string> sbatch_arguments(const SlurmOptions& o, const std::string& kind,
                                          const std::string& hash, const std::string& job_dir);

// The sbatch arguments of a job array of `tasks` stages of one kind, named `name`
// ("gwrl-<kind>-array-<digest>"), its Slurm output in `dir`.
std::vector<std::string> sbatch_array_arguments(const SlurmOptions& o, const std::string& kind,
                                                const std::string& name, int tasks,
                                                const std::string& dir);

// Whether a job whose status file says "done" is adopted, from Slurm's view of the job
// taken after that file was read. Slurm can lose a cancel's SIGTERM (sent before the
// job's process is tracked, e.g. within ~50 ms of its start); the job then finishes and
// seals its outputs although Slurm says CANCELLED. The rule: outputs count only if they
// were sealed before Slurm ended the job.
//   state ""  (Slurm no longer knows the job)            -> kAdopt (no sign of an end)
//   COMPLETED, or not ended (RUNNING, PENDING, ...)       -> kAdopt (asked after the seal)
//   COMPLETING (exiting, or being killed: undecided)      -> kWait
//   any other end (CANCELLED, TIMEOUT, FAILED, ...)       -> kAdopt if sealed_at < end_time,
//                                                            else kReject
// end_time: Slurm's EndTime in epoch seconds (whole seconds: the end lies in
// [end_time, end_time + 1), so a seal within that second counts as after it); -1 unknown.
// sealed_at: the status file's seal time in epoch seconds; -1 unknown.
enum class SealedVerdict { kAdopt, kWait, kReject };
SealedVerdict sealed_verdict(const std::string& state, double end_time, double sealed_at);

// Whether sbatch, squeue and scancel are in PATH (a Slurm login node).
bool slurm_tools_found();

// Throws std::runtime_error if sbatch, squeue or scancel is not in PATH.
std::shared_ptr<StageLauncher> make_slurm_launcher(SlurmOptions options);

}  // namespace gwrl::experiment
