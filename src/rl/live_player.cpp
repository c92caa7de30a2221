// Live episodes of a trained policy (see live_player.h).
#include "rl/live_player.h"

#include <stdexcept>

#include "models/image_batch.h"

namespace gwrl::rl {
namespace {

// The representation a policy trained on `trained` acts through from `modality`.
std::string acting_repr(const std::string& trained, const std::string& modality) {
  if (modality != "attr" && modality != "v")
    throw std::invalid_argument("unknown modality '" + modality + "' (known: attr, v)");
  const ReprSpec spec = parse_repr(trained);
  if (!spec.unimodal()) return spec.model + "_" + modality;
  if (spec.modality != modality)
    throw std::invalid_argument("this policy was trained on the unimodal representation '" +
                                trained + "' and can only act from '" + spec.modality + "'");
  return spec.name;
}

}  // namespace

LivePlayer::LivePlayer(PolicyCheckpoint policy, const ModelPaths& models,
                       const std::string& modality, uint64_t seed, bool deterministic)
    : policy_(std::move(policy)), modality_(modality), env_(envs::make_env(policy_.env)) {
  encoder_ = make_observation_encoder(acting_repr(policy_.repr, modality), *env_, models);
  live_ = std::make_unique<LiveEpisode>(*policy_.policy, *env_, *encoder_, seed, deterministic);
}

std::optional<Reconstruction> LivePlayer::reconstruction() const {
  if (!encoder_->translates()) return std::nullopt;
  const EpisodeFrame& f = frame();
  const int size = env_->image_size();
  if (modality_ == "v") {
    const nn::Tensor attr = nn::Tensor::from_data({1, int64_t(f.attr.size())}, f.attr);
    return Reconstruction{"attr", models::tensor_to_image(encoder_->image_from_attr(attr), 0), {}};
  }
  const nn::Tensor read =
      encoder_->attr_from_image(models::images_to_tensor(f.image.data(), 1, size));
  std::vector<float> attr(read.data(), read.data() + read.numel());
  Image drawn(size, size);
  env_->render_attributes(attr, drawn.rgb.data());
  return Reconstruction{"v", std::move(drawn), std::move(attr)};
}

}  // namespace gwrl::rl
