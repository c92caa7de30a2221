// Garbage collection of the stage cache: removing an experiment keeps its stage outputs
// (another experiment may share them); collect_garbage deletes the directories under
// <data_dir>/cache that no stored experiment refers to, and their cache rows.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "experiment/service.h"

namespace gwrl::experiment {

struct GcReport {
  std::vector<std::string> removed;  // directories relative to the data directory, sorted
  int64_t bytes = 0;                 // their total file size
  int kept = 0;                      // cache directories still referred to
};

// Refuses (std::runtime_error) while any experiment is running here or in another live
// process, since a running stage's inputs and checkpoints live in the cache. A stage
// refers to cache/<kind>-<hash> (and its .partial checkpoint directory) whatever its
// status, so pending, failed and cancelled experiments keep what a resume would reuse.
// `dry_run` reports without deleting.
GcReport collect_garbage(ExperimentService& service, const std::string& data_dir, bool dry_run);

}  // namespace gwrl::experiment
