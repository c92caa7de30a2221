// The run store's record of a stage not yet run, from its spec (experiment/stages.h): what
// an experiment's creation stores and what the estimates replay.
#pragma once

#include "experiment/stages.h"
#include "store/records.h"

namespace gwrl::experiment {

// Key, kind, hash, config and deps of `spec`; status and times as a new record has them.
store::StageRecord pending_stage_record(const StageSpec& spec);

}  // namespace gwrl::experiment
