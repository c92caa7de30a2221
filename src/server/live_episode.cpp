// Live episodes (see live_episode.h): the policy stage's checkpoint, with its model files
// found where the stage's inputs are now, played by rl::LivePlayer; each frame as JSON with
// PNG data URLs.
#include "server/live_episode.h"

#include <algorithm>
#include <cstdio>

#include "envs/env.h"
#include "rl/live_player.h"
#include "rl/policy_checkpoint.h"
#include "server/data_url.h"

namespace gwrl::server {
namespace {

namespace fs = std::filesystem;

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
      if (e.is_regular_file() && ext != ".json" && ext != ".png" && ext != ".svg")
        candidates.push_back(e.path());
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

// The checkpoint's model files, found where the policy stage's inputs are now.
rl::ModelPaths located_models(const rl::PolicyCheckpoint& ckpt, const LiveEpisodeSpec& spec) {
  rl::ModelPaths models = ckpt.models;
  models.vae = locate(models.vae, spec.inputs, "vae");
  models.model = locate(models.model, spec.inputs, "model");
  return models;
}

rl::LivePlayer make_player(const LiveEpisodeSpec& spec) {
  rl::PolicyCheckpoint ckpt = load_checkpoint(spec.policy_dir);
  const rl::ModelPaths models = located_models(ckpt, spec);
  try {
    return rl::LivePlayer(std::move(ckpt), models, spec.modality, spec.seed);
  } catch (const std::invalid_argument& e) {
    throw ApiError(400, e.what(), "modality");
  }
}

class PolicyEpisode final : public EpisodeSession {
 public:
  explicit PolicyEpisode(const LiveEpisodeSpec& spec)
      : spec_(spec), player_(make_player(spec)), current_(make_frame(player_.frame())) {}

  json info() const override {
    const rl::PolicyCheckpoint& p = player_.policy();
    return {{"policy", spec_.policy_id},
            {"environment", p.env},
            {"trained_on", p.repr},
            {"acting_through", player_.acting_through()},
            {"modality", spec_.modality},
            {"seed", spec_.seed},
            {"max_steps", player_.env().max_steps()},
            {"timesteps_trained", p.num_timesteps}};
  }
  json frame() const override { return current_; }
  bool done() const override { return player_.done(); }
  json step() override {
    if (done()) throw ApiError(409, "the episode is over", "episode");
    current_ = make_frame(player_.step());
    return current_;
  }
  json set_sensors(const json& r) override {
    if (done()) throw ApiError(409, "the episode is over", "episode");
    rl::SensorSwitches s = player_.sensors();
    for (const char* key : {"camera", "attributes"})
      if (r.contains(key)) {
        if (!r[key].is_boolean())
          throw ApiError(400, std::string("'") + key + "' must be true or false", key);
        (std::string(key) == "camera" ? s.camera : s.attributes) = r[key].get<bool>();
      }
    if (r.contains("noise")) {
      if (!r["noise"].is_number() ||
          !(r["noise"].get<double>() >= 0 && r["noise"].get<double>() <= 10))
        throw ApiError(400, "'noise' must be a number in [0, 10]", "noise");
      s.noise = r["noise"].get<double>();
    }
    if (s == player_.sensors()) return current_;
    player_.set_sensors(s);
    changes_.push_back(
        {{"step", player_.frame().step}, {"sensors", sensors_json()}, {"label", change_label(s)}});
    current_ = make_frame(player_.frame());
    return current_;
  }

 private:
  json sensors_json() const {
    const rl::SensorSwitches& s = player_.sensors();
    return {{"camera", s.camera}, {"attributes", s.attributes}, {"noise", s.noise}};
  }
  static std::string change_label(const rl::SensorSwitches& s) {
    std::string l = s.camera && s.attributes ? "both sensors"
                    : s.camera               ? "attributes cut"
                    : s.attributes           ? "camera cut"
                                             : "both cut";
    if (s.noise > 0) {
      char b[32];
      std::snprintf(b, sizeof b, ", noise %g", s.noise);
      l += b;
    }
    return l;
  }

  json make_frame(const rl::EpisodeFrame& f) const {
    const envs::EnvSpec& env = player_.env().spec();
    json frame = {{"step", f.step},
                  {"done", f.terminated || f.truncated},
                  {"terminated", f.terminated},
                  {"truncated", f.truncated},
                  {"modality", spec_.modality},
                  {"action", f.action},
                  {"action_label", env.action_label(f.action)},
                  {"reward", f.reward},
                  {"return", f.episode_return},
                  {"attributes", {{"names", env.attr_names}, {"values", f.attr}}},
                  {"state", {{"names", player_.env().state_names()}, {"values", f.state}}},
                  {"image", png_data_url(to_image(f.image, env.image_size))}};
    // What the policy reads: attr | v | fused | none (a dead sensor), and every change of
    // the sensors so far (the timeline's marks).
    frame["sensors"] = sensors_json();
    frame["sensors"]["reading"] = f.source;
    frame["sensors"]["condition"] = f.sensor_condition;
    frame["input_changes"] = changes_;
    frame["reconstruction"] = reconstruction();
    return frame;
  }

  json reconstruction() const {
    const auto r = player_.reconstruction();
    if (!r) return nullptr;
    const rl::SensorSwitches& s = player_.sensors();
    const bool cut = !s.camera || !s.attributes;
    const std::string noisy = s.noise > 0 ? "noisy " : "";
    if (r->from == "attr")
      return {
          {"from", "attr"},
          {"image", png_data_url(r->image)},
          {"caption", cut ? "camera cut: the image the GW imagines from the " + noisy + "attributes"
                          : "imagined from the attributes"}};
    return {{"from", "v"},
            {"image", png_data_url(r->image)},
            {"attributes", {{"names", player_.env().spec().attr_names}, {"values", r->attr}}},
            {"caption",
             cut ? "attributes cut: the attributes the GW reads from the " + noisy + "image, drawn"
                 : "the attributes read from the image, drawn"}};
  }

  LiveEpisodeSpec spec_;
  rl::LivePlayer player_;
  json changes_ = json::array();
  json current_;
};

}  // namespace

std::unique_ptr<EpisodeSession> make_live_episode(const LiveEpisodeSpec& spec) {
  return std::make_unique<PolicyEpisode>(spec);
}

}  // namespace gwrl::server
