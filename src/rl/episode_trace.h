// A per-step trace of evaluated episodes as CSV (`gwrl eval --trace`): the raw state, whether
// the object is in view, the action and reward, the code the policy read, and for a policy
// on a multimodal model the other modality's code of the same state with the policy's mean
// action on each, so that a zero-shot failure can be found where the two codes part.
#pragma once

#include <memory>
#include <ostream>
#include <string>

#include "envs/env.h"
#include "rl/evaluation.h"
#include "rl/observation.h"
#include "rl/policy.h"

namespace gwrl::rl {

class EpisodeTrace {
 public:
  // `other`: the other modality's encoder of the policy's multimodal model, or null.
  // `label` fills the first column (the policy's file, say), so traces concatenate.
  EpisodeTrace(std::ostream& out, const envs::Env& env, const ActorCriticPolicy& policy,
               ObservationEncoder* other, std::string label);
  // The header line; once per file.
  void write_header();
  // One row; pass as EvalOptions::on_step.
  void record(const StepRecord& r);

 private:
  void write_mean_action(const float* features);

  std::ostream& out_;
  std::unique_ptr<envs::Env> env_;  // object visibility re-renders: a copy of our own
  const ActorCriticPolicy& policy_;
  ObservationEncoder* other_;
  std::string label_;
  PolicyWorkspace ws_;
  AlignedFloats other_features_;  // [other->dim()]
  Rng unused_{0};                 // deterministic actions draw nothing
};

}  // namespace gwrl::rl
