// A token bucket: at most `burst` requests at once and `per_second` on average, so that a
// page dragging a slider (or a script) cannot keep the server's workers decoding.
#pragma once

#include <algorithm>
#include <chrono>
#include <mutex>

namespace gwrl::server {

class RateLimit {
 public:
  RateLimit(double per_second, double burst) : rate_(per_second), burst_(burst), tokens_(burst) {}
  using Clock = std::chrono::steady_clock;
  // Takes a token; false when none is left (answer 429).
  bool take() { return take(Clock::now()); }
  bool take(Clock::time_point now) {
    std::lock_guard lock(mutex_);
    if (started_)
      tokens_ =
          std::min(burst_, tokens_ + rate_ * std::chrono::duration<double>(now - last_).count());
    started_ = true;
    last_ = now;
    if (tokens_ < 1) return false;
    tokens_ -= 1;
    return true;
  }

 private:
  double rate_, burst_, tokens_;
  bool started_ = false;
  Clock::time_point last_;
  std::mutex mutex_;
};

}  // namespace gwrl::server
