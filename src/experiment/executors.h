// The stage executors: small adapters from a stage's settings to the envs, models and rl
// libraries. What each writes into its stage directory (besides manifest.json and
// results.json, which the runner adds):
//   dataset  data.gwds, meta.json, contact_sheet.png            (envs::generate_dataset)
//   vae      vae.gwck, latents.bin (every item's latent), config.json, eval.json,
//            traversal.png, reconstructions.png
//   gw       gw.gwck, config.json, eval.json, translations.png
//   avae     avae.gwck, config.json, eval.json, translations.png
//   random   random.json: per-episode returns of a uniformly random policy
//   policy   policy.ckpt (rl checkpoint, resumable while running), train.json
//   eval     eval.json: per test modality the episode returns; the result rows
//   report   results.csv, results.md, summary.json (rows and aggregates), fig3_<env>_<algo>.svg
#pragma once

#include "experiment/stage_context.h"

namespace gwrl::experiment {

ExecutorMap default_executors();

}  // namespace gwrl::experiment
