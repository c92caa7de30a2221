// Bounded, id-numbered event backlog with blocking waits for SSE streams.
#include "server/event_hub.h"

#include <chrono>

namespace gwrl::server {

void EventHub::publish(const std::string& type, const std::string& data) {
  {
    std::lock_guard lock(mutex_);
    events_.push_back({next_id_++, type, data});
    while (events_.size() > backlog_) events_.pop_front();
  }
  changed_.notify_all();
  std::lock_guard lock(listener_mutex_);
  if (listener_) listener_();
}

void EventHub::set_listener(std::function<void()> listener) {
  std::lock_guard lock(listener_mutex_);
  listener_ = std::move(listener);
}

std::vector<Event> EventHub::wait_after(uint64_t after_id, int timeout_ms) {
  std::unique_lock lock(mutex_);
  changed_.wait_for(lock, std::chrono::milliseconds(timeout_ms),
                    [&] { return closed_ || (!events_.empty() && events_.back().id > after_id); });
  std::vector<Event> out;
  for (const auto& e : events_)
    if (e.id > after_id) out.push_back(e);
  return out;
}

uint64_t EventHub::last_id() const {
  std::lock_guard lock(mutex_);
  return next_id_ - 1;
}

void EventHub::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  changed_.notify_all();
}

bool EventHub::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

std::string EventHub::format(const Event& event) {
  std::string out = "id: " + std::to_string(event.id) + "\nevent: " + event.type + "\n";
  // SSE data lines may not contain newlines; JSON from nlohmann's dump() has none, but
  // split anyway so any text stays well-formed.
  size_t start = 0;
  while (true) {
    const size_t nl = event.data.find('\n', start);
    out += "data: " + event.data.substr(start, nl == std::string::npos ? nl : nl - start) + "\n";
    if (nl == std::string::npos) break;
    start = nl + 1;
  }
  return out + "\n";
}

}  // namespace gwrl::server
