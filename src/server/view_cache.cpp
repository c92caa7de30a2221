// Views kept by stamp and second (see view_cache.h).
#include "server/view_cache.h"

namespace gwrl::server {

nlohmann::json ViewCache::get(const std::string& key, const std::string& stamp, bool clocked,
                              const std::function<nlohmann::json()>& make) {
  const int64_t second =
      std::chrono::duration_cast<std::chrono::seconds>(std::chrono::steady_clock::now() - epoch_)
          .count();
  {
    std::lock_guard lock(mutex_);
    const auto it = entries_.find(key);
    if (it != entries_.end() && it->second.stamp == stamp &&
        (!clocked || it->second.second == second))
      return it->second.view;
  }
  nlohmann::json view = make();
  std::lock_guard lock(mutex_);
  if (entries_.size() >= kMaxEntries) entries_.clear();
  entries_[key] = {stamp, second, view};
  return view;
}

size_t ViewCache::size() const {
  std::lock_guard lock(mutex_);
  return entries_.size();
}

}  // namespace gwrl::server
