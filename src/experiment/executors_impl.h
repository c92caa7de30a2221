// Internal to src/experiment: the stage executors behind default_executors(), one per
// stage kind, and the file names they agree on.
#pragma once

#include "experiment/stage_context.h"
#include "models/model_dir.h"

namespace gwrl::experiment {

using models::kAvaeFile;
using models::kGwFile;
using models::kVaeFile;
inline constexpr const char* kPolicyFile = "policy.ckpt";

// The nn kernels of the calling thread follow the stage's cores: the runner's changing
// count when it gives one, else the fixed ctx.threads (a job on a cluster node).
void use_stage_threads(const StageContext& ctx);  // executors.cpp

void run_vae(StageContext& ctx);  // executors_models.cpp
void run_gw(StageContext& ctx);
void run_avae(StageContext& ctx);
void run_random(StageContext& ctx);  // executors_rl.cpp
void run_policy(StageContext& ctx);
void run_eval(StageContext& ctx);
void run_robust(StageContext& ctx);

}  // namespace gwrl::experiment
