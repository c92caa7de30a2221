// Live episodes (see live_episode.h): rl::LiveEpisode steps the policy, observing through
// the representation of the chosen modality (for a multimodal model that may be the one
// the policy was not trained on: zero-shot transfer); the frame adds what the model
// reconstructs from the other modality. Acting from images, that is the image imagined
// from the attributes (GW translation attr -> v, then the VAE decoder; AVAE: its own
// decoder); acting from attributes, the attributes read from the image (v -> attr), drawn
// by the environment. Unimodal policies have no second modality to reconstruct from.
#include "server/live_episode.h"

#include <optional>

#include "envs/env.h"
#include "models/avae.h"
#include "models/gw.h"
#include "models/image_batch.h"
#include "models/vae.h"
#include "rl/evaluation.h"
#include "rl/observation.h"
#include "rl/policy_checkpoint.h"
#include "server/data_url.h"

namespace gwrl::server {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> attribute_names(const envs::Env& env) {
  if (env.name() == "simple-shapes" && env.attr_dim() == 11)
    return {"class 0 (diamond)", "class 1 (egg)", "class 2 (triangle)", "x", "y", "size",
            "cos \u03b8", "sin \u03b8", "r", "g", "b"};
  if (env.name() == "factory" && env.attr_dim() == 10)
    return {"robot x", "robot y", "robot cos \u03b8", "robot sin \u03b8", "table x", "table y",
            "table cos \u03b8", "table sin \u03b8", "hue cos", "hue sin"};
  std::vector<std::string> names;
  for (int i = 0; i < env.attr_dim(); ++i) names.push_back(std::string(1, 'a').append(std::to_string(i)));
  return names;
}

std::string action_label(const envs::Env& env, const std::vector<float>& action) {
  if (action.empty()) return "";
  if (env.name() == "simple-shapes") {
    static const char* names[] = {"no-op", "x+1", "y+1", "x\u22121", "y\u22121", "\u03b8+\u03c0/32", "\u03b8\u2212\u03c0/32"};
    const int a = int(action[0]);
    return a >= 0 && a < 7 ? names[a] : "";
  }
  if (env.name() == "factory" && action.size() == 2) return "forward " + std::to_string(action[0]).substr(0, 5) +
                                                             ", turn " + std::to_string(action[1]).substr(0, 5);
  return "";
}

Image to_image(const std::vector<uint8_t>& rgb, int size) {
  Image im(size, size);
  if (rgb.size() == im.rgb.size()) im.rgb = rgb;
  return im;
}

// A model file recorded in the policy checkpoint; if it moved, the file of that name in
// the policy's input directory for `role`.
std::string locate(const std::string& recorded, const std::map<std::string, fs::path>& inputs,
                   const std::string& role) {
  if (recorded.empty() || fs::exists(recorded)) return recorded;
  const auto it = inputs.find(role);
  if (it != inputs.end()) {
    const fs::path candidate = it->second / fs::path(recorded).filename();
    if (fs::exists(candidate)) return candidate.string();
  }
  throw ApiError(500, "the model file " + recorded + " of this policy is missing");
}

// The policy checkpoint of a policy stage's directory.
rl::PolicyCheckpoint load_checkpoint(const fs::path& dir) {
  std::vector<fs::path> candidates;
  if (fs::is_directory(dir))
    for (const auto& e : fs::directory_iterator(dir)) {
      const auto ext = e.path().extension();
      if (e.is_regular_file() && ext != ".json" && ext != ".png" && ext != ".svg") candidates.push_back(e.path());
    }
  std::sort(candidates.begin(), candidates.end(), [](const fs::path& a, const fs::path& b) {
    const bool pa = a.filename().string().find("policy") != std::string::npos;
    const bool pb = b.filename().string().find("policy") != std::string::npos;
    return pa != pb ? pa : a < b;
  });
  std::string errors;
  for (const auto& c : candidates) {
    try {
      return rl::load_policy_checkpoint(c.string());
    } catch (const std::exception& e) {
      errors += std::string("; ") + e.what();
    }
  }
  throw ApiError(500, "no policy checkpoint in " + dir.string() + errors);
}

class PolicyEpisode final : public EpisodeSession {
 public:
  explicit PolicyEpisode(const LiveEpisodeSpec& spec) : spec_(spec), ckpt_(load_checkpoint(spec.policy_dir)) {
    env_ = envs::make_env(ckpt_.env);
    const rl::ReprSpec trained = rl::parse_repr(ckpt_.repr);
    if (trained.unimodal() && trained.modality != spec.modality)
      throw ApiError(400, "this policy was trained on the unimodal representation '" + ckpt_.repr +
                              "' and can only act from '" + trained.modality + "'", "modality");
    acting_ = trained.unimodal() ? trained.name : trained.model + "_" + spec.modality;
    rl::ModelPaths models = ckpt_.models;
    models.vae = locate(models.vae, spec.inputs, "vae");
    models.model = locate(models.model, spec.inputs, "model");
    encoder_ = rl::make_observation_encoder(acting_, *env_, models);
    if (trained.model == "gw" || trained.model == "gw_nocycle" || trained.model == "clip") {
      vae_.emplace(models::VaeModel::load(models.vae));
      gw_.emplace(models::GwModel::load(models.model));
    } else if (trained.model == "avae") {
      avae_.emplace(models::AvaeModel::load(models.model));
    }
    live_ = std::make_unique<rl::LiveEpisode>(*ckpt_.policy, *env_, *encoder_, spec.seed, false);
    current_ = make_frame(live_->frame());
  }

  json info() const override {
    return {{"policy", spec_.policy_id}, {"environment", ckpt_.env}, {"trained_on", ckpt_.repr},
            {"acting_through", acting_}, {"modality", spec_.modality}, {"seed", spec_.seed},
            {"max_steps", env_->max_steps()}, {"timesteps_trained", ckpt_.num_timesteps}};
  }
  json frame() const override { return current_; }
  bool done() const override { return live_->done(); }
  json step() override {
    if (done()) throw ApiError(409, "the episode is over", "episode");
    current_ = make_frame(live_->step());
    return current_;
  }

 private:
  json make_frame(const rl::EpisodeFrame& f) const {
    const int size = env_->image_size();
    json action = f.action;
    json frame = {{"step", f.step}, {"done", f.terminated || f.truncated}, {"terminated", f.terminated},
                  {"truncated", f.truncated}, {"modality", spec_.modality}, {"action", action},
                  {"action_label", action_label(*env_, f.action)}, {"reward", f.reward},
                  {"return", f.episode_return},
                  {"attributes", {{"names", attribute_names(*env_)}, {"values", f.attr}}},
                  {"state", {{"names", env_->state_names()}, {"values", f.state}}},
                  {"image", png_data_url(to_image(f.image, size))}};
    frame["reconstruction"] = reconstruction(f, size);
    return frame;
  }

  json reconstruction(const rl::EpisodeFrame& f, int size) const {
    if (!gw_ && !avae_) return nullptr;
    using models::Modality;
    if (spec_.modality == "v") {  // the image imagined from the attributes
      const nn::Tensor attr = nn::Tensor::from_data({1, int64_t(f.attr.size())}, f.attr);
      const nn::Tensor images = gw_ ? vae_->decode(gw_->translate(Modality::kAttr, Modality::kV, attr))
                                    : avae_->decode(Modality::kV, avae_->encode_mean(Modality::kAttr, attr));
      return {{"from", "attr"}, {"image", png_data_url(models::tensor_to_image(images, 0))},
              {"caption", "imagined from the attributes"}};
    }
    // Acting from attributes: what the model reads from the image, drawn.
    const nn::Tensor image = models::images_to_tensor(f.image.data(), 1, size);
    const nn::Tensor attr = gw_ ? gw_->translate(Modality::kV, Modality::kAttr, vae_->encode_mean(image))
                                : avae_->decode(Modality::kAttr, avae_->encode_mean(Modality::kV, image));
    std::vector<float> values(attr.data(), attr.data() + attr.numel());
    std::vector<uint8_t> drawn(size_t(size) * size * 3);
    env_->render_attributes(values, drawn.data());
    return {{"from", "v"}, {"image", png_data_url(to_image(drawn, size))},
            {"attributes", {{"names", attribute_names(*env_)}, {"values", values}}},
            {"caption", "the attributes read from the image, drawn"}};
  }

  LiveEpisodeSpec spec_;
  rl::PolicyCheckpoint ckpt_;
  std::unique_ptr<envs::Env> env_;
  std::string acting_;
  std::unique_ptr<rl::ObservationEncoder> encoder_;
  std::optional<models::VaeModel> vae_;
  std::optional<models::GwModel> gw_;
  std::optional<models::AvaeModel> avae_;
  std::unique_ptr<rl::LiveEpisode> live_;
  json current_;
};

}  // namespace

std::unique_ptr<EpisodeSession> make_live_episode(const LiveEpisodeSpec& spec) {
  return std::make_unique<PolicyEpisode>(spec);
}

}  // namespace gwrl::server
