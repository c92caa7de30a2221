// Failing-sensor conditions (see sensor.h): per step, which modality each episode reads,
// the dead and noisy readings, and batched encoding of the mixed batch, one encoder call per
// modality, so that a condition that never leaves one modality encodes exactly as the
// plain evaluation does.
#include "rl/sensor.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <stdexcept>

namespace gwrl::rl {
namespace {

constexpr uint64_t kSensorStream = 0x73656e73;  // "sens"

std::string opposite(const std::string& modality) { return modality == "v" ? "attr" : "v"; }

std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

}  // namespace

const std::vector<std::string>& sensor_setting_names() {
  static const std::vector<std::string> n = {"switch", "switch_back", "flicker",
                                             "noise",  "fused",       "fused_cut"};
  return n;
}

std::string sensor_setting_name(SensorSetting s) {
  switch (s) {
    case SensorSetting::kInModality:
      return "in_modality";
    case SensorSetting::kCrossModal:
      return "cross_modal";
    case SensorSetting::kSwitch:
      return "switch";
    case SensorSetting::kSwitchBack:
      return "switch_back";
    case SensorSetting::kFlicker:
      return "flicker";
    case SensorSetting::kNoise:
      return "noise";
    case SensorSetting::kFused:
      return "fused";
    case SensorSetting::kFusedCut:
      return "fused_cut";
    case SensorSetting::kBlind:
      return "blind";
  }
  return "?";
}

SensorSetting parse_sensor_setting(const std::string& name) {
  for (SensorSetting s :
       {SensorSetting::kInModality, SensorSetting::kCrossModal, SensorSetting::kSwitch,
        SensorSetting::kSwitchBack, SensorSetting::kFlicker, SensorSetting::kNoise,
        SensorSetting::kFused, SensorSetting::kFusedCut, SensorSetting::kBlind})
    if (sensor_setting_name(s) == name) return s;
  throw std::invalid_argument("unknown sensor setting '" + name + "' (expected " +
                              join_names(sensor_setting_names()) + ")");
}

bool needs_two_encoders(SensorSetting s) {
  return s == SensorSetting::kFused || s == SensorSetting::kFusedCut;
}

std::string SensorCondition::label() const {
  const std::string name = sensor_setting_name(setting);
  switch (setting) {
    case SensorSetting::kSwitch:
    case SensorSetting::kSwitchBack:
    case SensorSetting::kFusedCut:
      return name + "@" + number(level);
    case SensorSetting::kFlicker:
    case SensorSetting::kNoise:
      return name + " " + number(level);
    default:
      return noise > 0 ? name + " +noise " + number(noise) : name;
  }
}

Rng sensor_rng(uint64_t seed, int episode) {
  return Rng(mix_seed(mix_seed(seed, kSensorStream), static_cast<uint64_t>(episode)));
}

envs::Observation dead_sensor(const envs::Observation& obs, const std::string& modality) {
  envs::Observation d = obs;
  if (modality == "attr")
    std::fill(d.attr.begin(), d.attr.end(), 0.0f);
  else
    std::fill(d.image.begin(), d.image.end(), uint8_t(0));
  return d;
}

envs::Observation with_noise(const envs::Observation& obs, const std::string& modality, double s,
                             Rng& rng) {
  envs::Observation n = obs;
  const float scale = float(s);
  if (modality == "attr") {
    for (float& a : n.attr) a += scale * rng.normal();
  } else {
    for (uint8_t& p : n.image) {
      const float v = std::nearbyint(float(p) + 255.0f * scale * rng.normal());
      p = uint8_t(std::clamp(v, 0.0f, 255.0f));
    }
  }
  return n;
}

SensorModel::SensorModel(ObservationEncoder& trained, ObservationEncoder* other,
                         SensorCondition condition)
    : trained_(trained), other_(other) {
  trained_modality_ = trained.spec().modality;
  other_modality_ = opposite(trained_modality_);
  if (other_) {
    if (other_->dim() != trained_.dim())
      throw std::invalid_argument("sensor model: '" + other_->spec().name + "' has " +
                                  std::to_string(other_->dim()) + " features, '" +
                                  trained_.spec().name + "' " + std::to_string(trained_.dim()));
    if (!same_representation_space(trained_.spec(), other_->spec()) ||
        other_->spec().modality != other_modality_)
      throw std::invalid_argument("sensor model: '" + other_->spec().name +
                                  "' is not the other modality of '" + trained_.spec().name + "'");
  }
  set_condition(condition);
}

void SensorModel::set_condition(const SensorCondition& c) {
  if (needs_two_encoders(c.setting) && !other_)
    throw std::invalid_argument("the setting '" + sensor_setting_name(c.setting) +
                                "' fuses two modalities: the representation '" +
                                trained_.spec().name + "' has one");
  if (c.noise < 0 || (c.setting == SensorSetting::kNoise && c.level < 0))
    throw std::invalid_argument("sensor noise must be >= 0");
  if (c.setting == SensorSetting::kFlicker && !(c.level >= 0 && c.level <= 1))
    throw std::invalid_argument("flicker probability must be in [0, 1]");
  condition_ = c;
}

bool SensorModel::needs_image() const {
  return trained_.needs_image() || (other_ && other_->needs_image());
}

SensorModel::Source SensorModel::source_at(int step, Rng& rng) const {
  const double k = condition_.level;
  switch (condition_.setting) {
    case SensorSetting::kInModality:
    case SensorSetting::kNoise:
      return Source::kTrained;
    case SensorSetting::kCrossModal:
      return Source::kOther;
    case SensorSetting::kSwitch:
      return step < k ? Source::kTrained : Source::kOther;
    case SensorSetting::kSwitchBack:
      return step < k ? Source::kOther : Source::kTrained;
    case SensorSetting::kFlicker:
      return rng.uniform() < k ? Source::kOther : Source::kTrained;
    case SensorSetting::kFused:
      return Source::kFused;
    case SensorSetting::kFusedCut:
      return step < k ? Source::kFused : Source::kOther;
    case SensorSetting::kBlind:
      return Source::kDead;
  }
  return Source::kTrained;
}

// Whether a slot with this source reads an image: a dead sensor keeps the training
// modality's shape (a black image of the observation's size), fused reads both.
bool SensorModel::reads_image(Source src) const {
  switch (src) {
    case Source::kTrained:
    case Source::kDead:
      return trained_modality_ == "v";
    case Source::kOther:
      return other_modality_ == "v";
    case Source::kFused:
      return true;
  }
  return true;
}

// The reading of one modality: the observation itself, or a noisy copy in `scratch`.
const envs::Observation* SensorModel::read(const envs::Observation& obs,
                                           const std::string& modality, Rng& rng,
                                           envs::Observation& scratch) const {
  const double s =
      condition_.setting == SensorSetting::kNoise ? condition_.level : condition_.noise;
  if (s <= 0) return &obs;
  scratch = with_noise(obs, modality, s, rng);
  return &scratch;
}

void SensorModel::features(const envs::Observation* const* obs, const int* steps, Rng* const* rngs,
                           int n, float* out, const std::function<void(int)>& render) {
  const int d = dim();
  slots_.assign(size_t(n), Slot{});
  scratch_.resize(size_t(2 * n));  // before any pointer into it is taken
  bool any_other = false, any_trained = false, any_fused = false;
  for (int i = 0; i < n; ++i) {
    Slot& s = slots_[size_t(i)];
    envs::Observation& scratch = scratch_[size_t(2 * i)];
    Source src = source_at(steps[i], *rngs[i]);
    if (src == Source::kOther && !other_) src = Source::kDead;
    if (render && reads_image(src)) render(i);
    switch (src) {
      case Source::kTrained:
        s = {trained_modality_, read(*obs[i], trained_modality_, *rngs[i], scratch), nullptr};
        break;
      case Source::kOther:
        s = {other_modality_, read(*obs[i], other_modality_, *rngs[i], scratch), nullptr};
        break;
      case Source::kDead:
        scratch = dead_sensor(*obs[i], trained_modality_);
        s = {"none", &scratch, nullptr};
        break;
      case Source::kFused:
        s = {"fused", read(*obs[i], trained_modality_, *rngs[i], scratch),
             read(*obs[i], other_modality_, *rngs[i], scratch_[size_t(2 * i + 1)])};
        any_fused = true;
        break;
    }
    (s.modality == other_modality_ ? any_other : any_trained) = true;
  }
  // One encoder call per encoder over its rows, in slot order: a batch that stays in one
  // modality is encoded exactly as a plain evaluation encodes it.
  auto encode_rows = [&](ObservationEncoder& enc, bool other_rows, bool fused_other, float* dst) {
    batch_.clear();
    rows_.clear();
    for (int i = 0; i < n; ++i) {
      const Slot& s = slots_[size_t(i)];
      if (fused_other ? s.other != nullptr : (s.modality == other_modality_) == other_rows) {
        batch_.push_back(fused_other ? s.other : s.reading);
        rows_.push_back(i);
      }
    }
    if (batch_.empty()) return;
    if (int(rows_.size()) == n && !fused_other) {
      enc.encode(batch_.data(), n, dst);
      return;
    }
    encoded_.resize(rows_.size() * size_t(d));
    enc.encode(batch_.data(), int(batch_.size()), encoded_.data());
    for (size_t r = 0; r < rows_.size(); ++r)
      std::memcpy(dst + size_t(rows_[r]) * d, encoded_.data() + r * d, sizeof(float) * d);
  };
  if (any_trained) encode_rows(trained_, false, false, out);
  if (any_other) encode_rows(*other_, true, false, out);
  if (any_fused) {
    // The fused state: the normalised (equal-weight) mean of the two encodings.
    std::vector<float> other_codes(size_t(n) * d);
    encode_rows(*other_, false, true, other_codes.data());
    for (int i = 0; i < n; ++i) {
      if (!slots_[size_t(i)].other) continue;
      float* row = out + size_t(i) * d;
      const float* o = other_codes.data() + size_t(i) * d;
      for (int k = 0; k < d; ++k) row[k] = 0.5f * row[k] + 0.5f * o[k];
    }
  }
}

const SettingTable& robustness_settings() {
  using T = Setting::Type;
  static const SettingTable t(
      "robustness",
      {Setting::choice_list("settings", sensor_setting_names(), sensor_setting_names(),
                            "the failing-sensor settings every policy is also evaluated under"),
       {"episodes",
        T::kInt,
        0,
        1e7,
        0,
        {},
        "episodes per grid point: the first N evaluation episodes (0: all eval_episodes)"},
       Setting::int_list("switch_steps", 0, 1e6, {10, 25, 50},
                         "a step k of the grid of switch, switch_back and fused_cut (k >= the "
                         "time limit: no switch)")
           .distinct_values(),
       Setting::number_list("flicker", 0, 1, {0.1, 0.25, 0.5},
                            "a probability p of the flicker grid")
           .distinct_values(),
       Setting::number_list(
           "noise", 0, 10, {0.05, 0.1, 0.2},
           "a noise scale s of the noise grid (attribute units; image pixels in [0, 1])")
           .distinct_values()});
  return t;
}

std::string robustness_grid_of(const std::string& setting) {
  const SensorSetting s = parse_sensor_setting(setting);
  if (s == SensorSetting::kFlicker) return "flicker";
  if (s == SensorSetting::kNoise) return "noise";
  if (s == SensorSetting::kFused) return "";
  return "switch_steps";
}

}  // namespace gwrl::rl
