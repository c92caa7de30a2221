// Fan-out of backend events to server-sent-event streams: events get increasing ids and
// stay in a bounded backlog, so a reconnecting browser (Last-Event-ID) misses nothing
// recent, and a slow client never blocks the producer.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

namespace gwrl::server {

struct Event {
  uint64_t id = 0;
  std::string type;
  std::string data;  // JSON text
};

class EventHub {
 public:
  explicit EventHub(size_t backlog = 1000) : backlog_(backlog) {}

  void publish(const std::string& type, const std::string& data);
  // Waits up to `timeout_ms` for events after `after_id`; returns them (maybe none).
  std::vector<Event> wait_after(uint64_t after_id, int timeout_ms);
  uint64_t last_id() const;
  // Wakes every waiter for good (server shutdown).
  void close();
  bool closed() const;
  // Called (from the publishing thread) after every publish; the connection loop's wake-up.
  void set_listener(std::function<void()> listener);

  // One SSE message ("id: ..\nevent: ..\ndata: ..\n\n").
  static std::string format(const Event& event);

 private:
  size_t backlog_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Event> events_;
  uint64_t next_id_ = 1;
  bool closed_ = false;
  std::mutex listener_mutex_;
  std::function<void()> listener_;
};

}  // namespace gwrl::server
