// Live episodes of a trained policy (see live_player.h).
#include "rl/live_player.h"

#include <stdexcept>

#include "models/image_batch.h"

namespace gwrl::rl {

LivePlayer::LivePlayer(PolicyCheckpoint policy, const ModelPaths& models,
                       const std::string& modality, uint64_t seed, bool deterministic)
    : policy_(std::move(policy)), modality_(modality), env_(envs::make_env(policy_.env)) {
  const std::string acting = acting_repr(policy_.repr, modality);
  // One load of the models for both modalities' encoders and the reconstructions.
  const std::shared_ptr<const LoadedModels> loaded = load_models(acting, *env_, models);
  encoder_ = make_observation_encoder_on(acting, *env_, loaded);
  const std::string other = other_modality(modality);
  if (!encoder_->spec().unimodal())
    other_ = make_observation_encoder_on(acting_repr(policy_.repr, other), *env_, loaded);
  live_ = std::make_unique<LiveEpisode>(
      *policy_.policy, *env_,
      std::make_unique<SensorModel>(*encoder_, other_.get(), SensorCondition{}), seed,
      deterministic);
}

void LivePlayer::set_sensors(const SensorSwitches& s) {
  if (!(s.noise >= 0 && s.noise <= 10))
    throw std::invalid_argument("sensor noise must be in [0, 10]");
  const bool acting_on = modality_ == "v" ? s.camera : s.attributes;
  const bool other_on = modality_ == "v" ? s.attributes : s.camera;
  SensorCondition c;
  c.setting = acting_on  ? SensorSetting::kInModality
              : other_on ? SensorSetting::kCrossModal
                         : SensorSetting::kBlind;
  c.noise = s.noise;
  live_->set_sensors(c);
  switches_ = s;
}

std::optional<Reconstruction> LivePlayer::reconstruction() const {
  if (!encoder_->translates()) return std::nullopt;
  if (!switches_.camera && !switches_.attributes) return std::nullopt;
  const EpisodeFrame& f = frame();
  const int size = env_->image_size();
  // From the modality the policy does not act from; with a sensor cut, from the remaining
  // one, as its sensor delivers it (the reading the policy acts from).
  std::string from = modality_ == "v" ? "attr" : "v";
  const std::vector<float>* attr_in = &f.attr;
  const std::vector<uint8_t>* image_in = &f.image;
  if (!switches_.camera || !switches_.attributes) {
    from = switches_.camera ? "v" : "attr";
    attr_in = &live_->reading().attr;
    if (from == "v") image_in = &live_->reading().image;
  }
  if (from == "attr") {
    const nn::Tensor attr = nn::Tensor::from_data({1, int64_t(attr_in->size())}, *attr_in);
    return Reconstruction{"attr", models::tensor_to_image(encoder_->image_from_attr(attr), 0), {}};
  }
  const nn::Tensor read =
      encoder_->attr_from_image(models::images_to_tensor(image_in->data(), 1, size));
  std::vector<float> attr(read.data(), read.data() + read.numel());
  Image drawn(size, size);
  env_->render_attributes(attr, drawn.rgb.data());
  return Reconstruction{"v", std::move(drawn), std::move(attr)};
}

}  // namespace gwrl::rl
