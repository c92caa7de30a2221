// A live episode of a trained policy for the dashboard: the policy's stage output (its
// checkpoint), the representation it acts through (VAE, GW or AVAE inputs) and the
// environment, stepped one action at a time, each frame with the image, the attributes
// and what the GW reconstructs from the other modality.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include "server/api_backend.h"

namespace gwrl::server {

struct LiveEpisodeSpec {
  std::string policy_id;
  std::filesystem::path policy_dir;                     // the policy stage's output
  json config;                                          // the policy stage's settings
  std::map<std::string, std::filesystem::path> inputs;  // role (model, vae) -> output dir
  std::string modality;                                 // "attr" | "v": what the policy sees
  uint64_t seed = 0;                                    // the episode's start state
};

// Throws ApiError (400 when the policy cannot act from `modality`).
std::unique_ptr<EpisodeSession> make_live_episode(const LiveEpisodeSpec& spec);

}  // namespace gwrl::server
