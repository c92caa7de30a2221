// The stage executors: small adapters from a stage's settings to the envs, models and rl
// libraries. What each writes into its stage directory (besides manifest.json and
// results.json, which the runner adds):
//   dataset  data.gwds, meta.json, contact_sheet.png            (envs::generate_dataset)
//   vae      checkpoint + reconstructions/traversal PNGs, latents of the dataset
//   gw       checkpoint + translation/reconstruction PNGs
//   avae     checkpoint + reconstruction/translation PNGs
//   random   random.json: per-episode returns of a uniformly random policy
//   policy   policy checkpoint (+ a resumable training checkpoint while running)
//   eval     eval.json: per test modality the episode returns; result rows
//   report   results.csv, results.json, results.md, fig3_<env>_<algo>.svg
#pragma once

#include <string>
#include <vector>

#include "experiment/stage_context.h"

namespace gwrl::experiment {

ExecutorMap default_executors();

// Episode seeds shared by the random-policy baseline and every evaluation, so the
// normalised return compares returns on the same start states.
uint64_t episode_seed(uint64_t eval_seed, int64_t episode);

// Mean return of a uniformly random policy over `episodes` episodes of `env`.
std::vector<double> random_policy_returns(const std::string& env, int64_t episodes, uint64_t seed);

}  // namespace gwrl::experiment
