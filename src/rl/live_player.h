// A trained policy playing one live episode for the dashboard: the policy checkpoint, the
// environment, the encoder of the modality it acts from (for a multimodal model possibly
// the one it was not trained on: zero-shot transfer), and, each frame, what the model
// reconstructs from the other modality, computed with the models the encoder loaded.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "envs/env.h"
#include "rl/evaluation.h"
#include "rl/observation.h"
#include "rl/policy_checkpoint.h"
#include "util/image.h"

namespace gwrl::rl {

// What the model makes of the modality the policy does not act from. Acting from images:
// the image imagined from the attributes (GW translation attr -> v and the VAE decoder, or
// the AVAE's decoder). Acting from attributes: the attributes read from the image
// (v -> attr), drawn by the environment.
struct Reconstruction {
  std::string from;         // the modality it was made from: "attr" | "v"
  Image image;              // [H, W, 3]
  std::vector<float> attr;  // the attributes read from the image (from == "v" only)
};

// The live view's sensor controls: which sensors work and the noise on their readings.
struct SensorSwitches {
  bool camera = true, attributes = true;
  double noise = 0;  // Gaussian, attribute units / image pixels in [0, 1]
  bool operator==(const SensorSwitches&) const = default;
};

class LivePlayer {
 public:
  // `models` are the encoder's model files (the checkpoint's, or where they moved to).
  // Throws std::invalid_argument when a unimodal policy is asked to act from the other
  // modality, std::runtime_error for missing or mismatched model files.
  LivePlayer(PolicyCheckpoint policy, const ModelPaths& models, const std::string& modality,
             uint64_t seed, bool deterministic = false);

  const PolicyCheckpoint& policy() const { return policy_; }
  const envs::Env& env() const { return *env_; }
  const std::string& modality() const { return modality_; }
  const std::string& acting_through() const { return encoder_->spec().name; }

  const EpisodeFrame& frame() const { return live_->frame(); }
  bool done() const { return live_->done(); }
  const EpisodeFrame& step() { return live_->step(); }
  // Of the current frame; none for a unimodal policy or with no working sensor. With one
  // sensor cut, what the model makes of the remaining one (its noisy reading, if noise).
  std::optional<Reconstruction> reconstruction() const;

  // Cuts, restores or adds noise to the sensors from the current frame on: with its
  // sensor cut, a multimodal policy acts from the other modality, a unimodal one from a
  // dead reading (zeros / a black image). Throws std::invalid_argument for noise < 0.
  void set_sensors(const SensorSwitches& s);
  const SensorSwitches& sensors() const { return switches_; }

 private:
  PolicyCheckpoint policy_;
  std::string modality_;
  std::unique_ptr<envs::Env> env_;
  std::unique_ptr<ObservationEncoder> encoder_;
  std::unique_ptr<ObservationEncoder> other_;  // the other modality (multimodal only)
  std::unique_ptr<LiveEpisode> live_;
  SensorSwitches switches_;
};

}  // namespace gwrl::rl
