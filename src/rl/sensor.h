// Failing sensors: what a policy observes when its training modality's sensor fails
// during an episode (docs/results.md, "Robustness"). Beside in-modality and cross-modal,
// the observation switches modality at step k (both ways), flickers to the other modality
// with probability p per step, carries Gaussian noise of scale s (on the attribute vector or
// on the image's pixels, before the encoders), or is the fused workspace state of both
// modalities (the normalised mean of the two encodings, the GW library's fixed shared
// selection), whose training-modality weight may go to zero at step k. For a unimodal
// representation "the other modality" is a dead sensor: zero attributes or a black image.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "envs/env.h"
#include "rl/observation.h"
#include "util/rng.h"
#include "util/settings.h"

namespace gwrl::rl {

enum class SensorSetting {
  kInModality,  // the training modality throughout
  kCrossModal,  // the other modality throughout
  kSwitch,      // training modality for steps < k, then the other (level = k)
  kSwitchBack,  // the other modality for steps < k, then the training one (level = k)
  kFlicker,     // each step the other modality with probability p (level = p)
  kNoise,       // training modality + N(0, s^2) (level = s; pixels in [0, 1] units)
  kFused,       // (e_train + e_other) / 2 throughout (level = 0.5, the other's weight)
  kFusedCut,    // fused for steps < k, then the training modality's weight is 0 (level = k)
  kBlind,       // no working sensor: the training modality's dead reading (live view only)
};

struct SensorCondition {
  SensorSetting setting = SensorSetting::kInModality;
  double level = 0;
  // Gaussian noise added to every reading (the live view's noise control); kNoise is
  // in-modality with noise = level.
  double noise = 0;
  // "switch@25", "switch_back@25", "flicker 0.25", "noise 0.1", "fused", "fused_cut@25".
  std::string label() const;
};

// The names of the failing-sensor settings, as configs and result rows spell them:
// switch, switch_back, flicker, noise, fused, fused_cut.
const std::vector<std::string>& sensor_setting_names();
std::string sensor_setting_name(SensorSetting s);             // also in_modality, cross_modal
SensorSetting parse_sensor_setting(const std::string& name);  // throws std::invalid_argument
// Fused settings need a multimodal representation (two encoders into one space).
bool needs_two_encoders(SensorSetting s);

// The per-episode generator of sensor draws (flicker coins, noise), independent of the
// action draws, so a condition that draws nothing leaves the actions unchanged.
Rng sensor_rng(uint64_t seed, int episode);

// Turns the observations of a batch of episodes into policy features under a condition.
// `trained` encodes the training modality; `other` the other modality of the same model
// (nullptr for a unimodal representation: then the other modality is a dead sensor seen
// through `trained`). Both must produce dim() features.
class SensorModel {
 public:
  SensorModel(ObservationEncoder& trained, ObservationEncoder* other, SensorCondition condition);

  const SensorCondition& condition() const { return condition_; }
  void set_condition(const SensorCondition& c);
  int dim() const { return trained_.dim(); }
  bool needs_image() const;
  // obs[i] is episode slot i's observation at step steps[i] (0 = just after reset); draws
  // from rngs[i]. out: [n, dim()]. With `render`, obs may come without images: render(i)
  // is called once slot i's source is drawn and reads the image, before the image is read,
  // so only the steps that look at the image pay for rendering it (a multimodal policy
  // trained on attributes renders nothing in-modality). Without it, images must be there
  // whenever needs_image().
  void features(const envs::Observation* const* obs, const int* steps, Rng* const* rngs, int n,
                float* out, const std::function<void(int)>& render = nullptr);
  // What slot i's sensors delivered in the last features() call: "attr", "v" (its reading
  // is reading(i)), "fused" (reading(i) is the training modality's) or "none" (a dead sensor).
  const std::string& source(int i) const { return slots_[size_t(i)].modality; }
  const envs::Observation& reading(int i) const { return *slots_[size_t(i)].reading; }

 private:
  struct Slot {
    std::string modality;
    const envs::Observation* reading = nullptr;  // through the encoder of `modality`
    const envs::Observation* other = nullptr;    // fused: the other modality's reading
  };
  enum class Source { kTrained, kOther, kFused, kDead };
  Source source_at(int step, Rng& rng) const;
  bool reads_image(Source src) const;
  const envs::Observation* read(const envs::Observation& obs, const std::string& modality, Rng& rng,
                                envs::Observation& scratch) const;

  ObservationEncoder& trained_;
  ObservationEncoder* other_;
  SensorCondition condition_;
  std::string trained_modality_, other_modality_;
  std::vector<Slot> slots_;
  std::vector<envs::Observation> scratch_;  // [2n] noisy or dead readings
  std::vector<const envs::Observation*> batch_;
  std::vector<int> rows_;
  std::vector<float> encoded_;  // [n, dim] of the other encoder (fused)
};

// A dead sensor's reading of `modality` ("attr": zeros, "v": a black image), the same shape
// as obs's.
envs::Observation dead_sensor(const envs::Observation& obs, const std::string& modality);
// obs with N(0, s^2) added to the modality's values (attr; or pixels, in [0, 1] units,
// rounded and clipped to bytes), drawn from rng.
envs::Observation with_noise(const envs::Observation& obs, const std::string& modality, double s,
                             Rng& rng);

// The `robustness` block of an experiment config: its settings (default: all), the grids
// (switch_steps, flicker, noise: lists of distinct values, each with its range and the
// values taken when the block leaves it out) and the episodes per grid point
// (docs/pipeline.md).
const SettingTable& robustness_settings();
// The grid a setting reads its levels from ("" for fused: one level, 0.5).
std::string robustness_grid_of(const std::string& setting);

}  // namespace gwrl::rl
