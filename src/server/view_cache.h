// The API's views of run-store records, kept until what they show can have changed: the
// change publisher, GET /api/experiments and every open page ask for the same views many
// times a second while a stage trains, and a running experiment's view replays its
// schedule over hundreds of stages. A view is kept while its stamp (the store's version,
// or the record itself once the experiment has ended) is the same and, for one that moves
// with the clock (an estimate of the time left), within the second it was made.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

namespace gwrl::server {

class ViewCache {
 public:
  // The view under `key`: the kept one if it was made with this `stamp` (and, when
  // `clocked`, in the current second), else `make()`'s, kept. `make` runs outside the lock,
  // so a slow view does not hold up the others; two callers may both make it.
  nlohmann::json get(const std::string& key, const std::string& stamp, bool clocked,
                     const std::function<nlohmann::json()>& make);
  size_t size() const;

 private:
  struct Entry {
    std::string stamp;
    int64_t second = 0;
    nlohmann::json view;
  };
  static constexpr size_t kMaxEntries = 4096;  // views of deleted experiments go at the limit
  mutable std::mutex mutex_;
  std::map<std::string, Entry> entries_;
  std::chrono::steady_clock::time_point epoch_ = std::chrono::steady_clock::now();
};

}  // namespace gwrl::server
