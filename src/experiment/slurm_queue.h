// Slurm's view of this data directory's jobs, for the Slurm launcher (slurm_launcher.h):
// one `squeue` call at most every poll interval, shared by every thread watching a stage,
// with array tasks listed one per line ("123_4"). Ended jobs stay in view for MinJobAge.
#pragma once

#include <chrono>
#include <map>
#include <mutex>
#include <string>

namespace gwrl::experiment {

struct SlurmJob {
  std::string id;  // "123", or "123_4" for task 4 of array job 123
  std::string name, state, reason;
  std::string end;  // squeue's EndTime, "2026-12-18T17:50:06" in local time, or N/A
  std::string comment;
};

// Job states after which the job will not run again (squeue's long names).
bool terminal_state(const std::string& state);
// squeue's EndTime -> epoch seconds; -1 for "N/A", "Unknown" or anything else.
double end_epoch(const std::string& end);

class SlurmQueue {
 public:
  // Keeps the jobs whose comment is `comment` ("gwrl <data dir>").
  SlurmQueue(std::string comment, double interval);
  // The last view, refreshed if older than the interval or `fresh`. A failing squeue (a busy
  // or restarting slurmctld) keeps the last view; the next poll retries.
  std::map<std::string, SlurmJob> snapshot(bool fresh = false);

 private:
  void refresh(std::chrono::steady_clock::time_point now);

  const std::string comment_;
  const double interval_;
  std::mutex mu_;
  std::map<std::string, SlurmJob> jobs_;
  std::chrono::steady_clock::time_point taken_;
  bool valid_ = false;
};

}  // namespace gwrl::experiment
