// The live episodes the dashboard is watching: each one a backend EpisodeSession behind
// its own lock, found by id. Bounded: starting one past the limit drops the least
// recently used, so abandoned browser tabs cannot pile up.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "server/api_backend.h"

namespace gwrl::server {

struct LiveEpisode {
  std::string id;
  std::mutex mutex;  // held while stepping
  std::unique_ptr<EpisodeSession> session;
  std::chrono::steady_clock::time_point last_used;
};

class EpisodeRegistry {
 public:
  explicit EpisodeRegistry(size_t limit = 16) : limit_(limit) {}
  std::shared_ptr<LiveEpisode> add(std::unique_ptr<EpisodeSession> session);
  // 404 ApiError when unknown.
  std::shared_ptr<LiveEpisode> get(const std::string& id);
  void remove(const std::string& id);  // 404 when unknown
  size_t size() const;

 private:
  size_t limit_;
  mutable std::mutex mutex_;
  uint64_t next_ = 1;
  std::map<std::string, std::shared_ptr<LiveEpisode>> episodes_;
};

}  // namespace gwrl::server
