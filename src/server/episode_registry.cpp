// Live episode bookkeeping: ids, per-episode locks, least-recently-used eviction.
#include "server/episode_registry.h"

#include <algorithm>

namespace gwrl::server {

std::shared_ptr<LiveEpisode> EpisodeRegistry::add(std::unique_ptr<EpisodeSession> session) {
  auto episode = std::make_shared<LiveEpisode>();
  episode->session = std::move(session);
  episode->last_used = std::chrono::steady_clock::now();
  std::lock_guard lock(mutex_);
  while (episodes_.size() >= limit_) {
    auto oldest = std::min_element(episodes_.begin(), episodes_.end(), [](auto& a, auto& b) {
      return a.second->last_used < b.second->last_used;
    });
    episodes_.erase(oldest);
  }
  episode->id = "ep" + std::to_string(next_++);
  episodes_[episode->id] = episode;
  return episode;
}

std::shared_ptr<LiveEpisode> EpisodeRegistry::get(const std::string& id) {
  std::lock_guard lock(mutex_);
  const auto it = episodes_.find(id);
  if (it == episodes_.end()) throw ApiError(404, "no live episode '" + id + "'", "episode");
  it->second->last_used = std::chrono::steady_clock::now();
  return it->second;
}

void EpisodeRegistry::remove(const std::string& id) {
  std::lock_guard lock(mutex_);
  if (episodes_.erase(id) == 0) throw ApiError(404, "no live episode '" + id + "'", "episode");
}

size_t EpisodeRegistry::size() const {
  std::lock_guard lock(mutex_);
  return episodes_.size();
}

}  // namespace gwrl::server
