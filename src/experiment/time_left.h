// Estimates of the time left: for a running stage from its progress rate (blended, while
// it is young, with what stages like it took), for a pending one from the measured wall
// time of finished stages of the same kind in the run store, and for an experiment by
// replaying the runner's schedule (dependencies, the stages that can advance at once, its
// priorities) over those estimates. Measured on this machine, so they carry its load and
// core count.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "store/records.h"

namespace gwrl::experiment {

// Wall times of finished, computed (not cached) stages, looked up from the most specific
// match down: the same config but the seed; the same kind, environment, representation and
// training modality; the same kind and environment; the same kind. Matches of the last
// three are scaled by the stage's budget (timesteps, steps, epochs, size or episodes).
class StageCosts {
 public:
  void add(const store::StageRecord& s);  // ignored unless done, computed and timed
  // Seconds a fresh run of `s` should take; 0 when its output is already in the store
  // (it will be reused); none when nothing like it has run here.
  std::optional<double> estimate(const store::StageRecord& s) const;
  size_t size() const { return samples_; }

 private:
  struct Sample {
    double seconds, budget;
  };
  std::map<std::string, std::vector<Sample>> by_key_;
  std::map<std::string, bool> done_hashes_;
  size_t samples_ = 0;
};

struct StageTimeLeft {
  std::optional<double> seconds;  // none: unknown (nothing like it measured, no progress yet)
};

// `now`: seconds since the epoch (store::now_seconds()).
StageTimeLeft stage_time_left(const store::StageRecord& s, const StageCosts& costs, double now);

struct ExperimentTimeLeft {
  double seconds = 0;  // until the last stage ends, with unknown stages counted as 0
  int unknown = 0;     // stages still to run whose time is unknown (seconds is then a floor)
  // Replayed with every ready stage started at once (slots unknown: a batch queue decides),
  // so `seconds` is the critical path: a floor that queue waits add to.
  bool queue_bound = false;
  std::map<int64_t, StageTimeLeft> stages;  // by stage id, every stage not yet finished
};

// `slots`: stages that advance at once (Runner::parallel_stages()); 0: unknown, as many as
// are ready (queue_bound).
ExperimentTimeLeft experiment_time_left(const std::vector<store::StageRecord>& stages,
                                        const StageCosts& costs, int slots, double now);

}  // namespace gwrl::experiment
