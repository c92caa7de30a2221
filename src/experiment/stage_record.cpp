// A pending stage's store record from its spec (experiment/stage_record.h).
#include "experiment/stage_record.h"

namespace gwrl::experiment {

store::StageRecord pending_stage_record(const StageSpec& spec) {
  store::StageRecord r;
  r.key = spec.key;
  r.kind = spec.kind;
  r.hash = spec.hash;
  r.config = spec.config.dump();
  r.deps = nlohmann::json(spec.deps).dump();
  return r;
}

}  // namespace gwrl::experiment
