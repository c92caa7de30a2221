// Policy evaluation as in the paper: N episodes (1000 by the authors), stochastic actions
// by default, each episode's reset seed and action draws fixed by (seed, episode index),
// so a trained policy and the uniformly random baseline see the same episodes.
// Normalised return = mean return - mean return of the random policy. Also a frame-by-
// frame runner of one live episode for the dashboard.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "envs/env.h"
#include "rl/observation.h"
#include "rl/policy.h"
#include "rl/sensor.h"

namespace gwrl::rl {

// One step of an evaluated episode, as EvalOptions::on_step sees it.
struct StepRecord {
  int episode = 0;
  int step = 0;                            // actions taken before this one
  const envs::Observation* obs = nullptr;  // what was observed (its image always rendered)
  std::span<const float> state;            // the raw state it shows (env.state_names())
  std::span<const float> features;         // what the policy read [dim]; empty for random
  std::span<const float> action;           // the action taken, clipped to the box
  float reward = 0;
  bool terminated = false, truncated = false;
};

struct EvalOptions {
  int episodes = 1000;
  uint64_t seed = 0;
  bool deterministic = false;  // argmax / mean actions instead of sampling
  int parallel_episodes = 64;  // episodes stepped together (batched encoding); no effect on results
  // Called after every step, in the order steps are taken (episodes interleave when
  // parallel_episodes > 1), for traces (rl/episode_trace.h). Images are then rendered
  // whatever the observation; results do not change.
  std::function<void(const StepRecord&)> on_step;
};

struct EvalResult {
  std::vector<double> returns;  // per episode, in episode order
  std::vector<int> lengths;
  double mean_return = 0, std_return = 0, mean_length = 0;
  double terminated_fraction = 0;  // episodes that ended by termination (success / crash)
};

// The reset seed of evaluation episode i (envs::episode_seed; random_policy_return plays the
// same episodes).
uint64_t eval_episode_seed(uint64_t seed, int episode);

// Runs the policy on options.episodes episodes of prototype's environment, observing it
// through `encoder` (which must produce policy.obs_dim() features).
EvalResult evaluate_policy(const ActorCriticPolicy& policy, const envs::Env& prototype,
                           ObservationEncoder& encoder, const EvalOptions& options);
// The same episodes observed through failing sensors (rl/sensor.h); sensor draws come from
// sensor_rng(options.seed, episode), so results are deterministic from the episode seed.
EvalResult evaluate_policy(const ActorCriticPolicy& policy, const envs::Env& prototype,
                           SensorModel& sensors, const EvalOptions& options);
// The same episodes with uniformly random actions (Discrete: uniform index; Box: uniform
// in the box, as gym's Space.sample()).
EvalResult random_policy_return(const envs::Env& prototype, const EvalOptions& options);

// The paper's score of a policy: its mean return minus the uniformly random policy's on the
// same episodes (random_mean_return: random_policy_return with the same EvalOptions).
struct NormalisedEval {
  EvalResult eval;
  double random_mean_return = 0;
  double normalised_return = 0;
};
double normalised_return(double mean_return, double random_mean_return);
NormalisedEval evaluate_normalised(const ActorCriticPolicy& policy, const envs::Env& prototype,
                                   ObservationEncoder& encoder, const EvalOptions& options,
                                   double random_mean_return);
NormalisedEval evaluate_normalised(const ActorCriticPolicy& policy, const envs::Env& prototype,
                                   SensorModel& sensors, const EvalOptions& options,
                                   double random_mean_return);

// One frame of a live episode.
struct EpisodeFrame {
  int step = 0;                // 0 = just after reset
  std::vector<uint8_t> image;  // [H, W, 3] RGB
  std::vector<float> attr;     // the normalised attributes
  std::vector<float> state;    // the raw state (env.state_names())
  std::vector<float> action;   // the action that led here (empty at step 0)
  float reward = 0;            // its reward
  double episode_return = 0;   // the sum so far
  bool terminated = false, truncated = false;
  // What the policy reads this frame: "attr" | "v" | "fused" | "none" (a dead sensor), under
  // the sensor condition labelled `sensor_condition` ("in_modality", "noise 0.1"...).
  std::string source, sensor_condition;
};

// Steps one episode of a policy frame by frame (for the dashboard's live view). Each frame's
// observation is read through the sensors when it is captured, so a sensor change applies
// to the current frame at once and to the action taken from it.
class LiveEpisode {
 public:
  LiveEpisode(const ActorCriticPolicy& policy, const envs::Env& prototype,
              ObservationEncoder& encoder, uint64_t seed, bool deterministic);
  LiveEpisode(const ActorCriticPolicy& policy, const envs::Env& prototype,
              std::unique_ptr<SensorModel> sensors, uint64_t seed, bool deterministic);
  const EpisodeFrame& frame() const { return frame_; }
  bool done() const { return frame_.terminated || frame_.truncated; }
  // Advances one step (throws std::logic_error once done) and returns the new frame.
  const EpisodeFrame& step();
  // Changes the sensors (throws std::invalid_argument for a condition they cannot serve)
  // and reads the current observation through them again.
  void set_sensors(const SensorCondition& c);
  const SensorCondition& sensors() const { return sensors_->condition(); }
  // The current observation as the sensors delivered it (noisy, or a dead reading).
  const envs::Observation& reading() const;

 private:
  void capture(const envs::Observation& obs);
  void sense();

  const ActorCriticPolicy& policy_;
  std::unique_ptr<SensorModel> sensors_;
  std::unique_ptr<envs::Env> env_;
  Rng rng_, sensor_rng_;
  bool deterministic_;
  envs::Observation obs_;
  PolicyWorkspace ws_;
  AlignedFloats features_;
  EpisodeFrame frame_;
};

}  // namespace gwrl::rl
