// The server's front end: one epoll thread owns every connection that is not being
// answered. It reads each request whole (head and body) before a worker sees it, so idle,
// half-open and slow clients cost a file descriptor, never a thread, and time out; and it
// writes /api/events streams itself, so a thousand dashboards cost no worker either.
// httplib's routing then answers the complete request on a worker (see HttpServer).
#pragma once

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

namespace gwrl::server {

class EventHub;

struct LoopOptions {
  int request_timeout_ms = 5000;        // a request (or a keep-alive pause) must end within this
  int stream_write_timeout_ms = 10000;  // an event stream that cannot send for this long is dropped
  int heartbeat_ms = 15000;             // SSE comment lines that keep idle streams open
  size_t max_head = 16 * 1024;          // request line and headers, bytes (431 beyond)
  size_t max_body = 1 << 20;            // request body, bytes (413 beyond)
  size_t max_connections = 4096;        // open connections (503 beyond)
  size_t max_stream_backlog = 1 << 20;  // unsent event bytes before a slow stream is dropped
};

// How an event stream request is answered: `response` (status line, headers and any first
// chunk) is written; if `stream` is set the connection then follows the hub after `cursor`,
// else it is closed once the response is out.
struct StreamStart {
  std::string response;
  bool stream = false;
  uint64_t cursor = 0;
};

// Where the bytes received on a connection stand: a request still arriving, one that is
// refused (`error`: a complete response to send before closing), or one complete request
// (`req` holds its head, the first `size` bytes hold all of it).
struct RequestFrame {
  enum class State { incomplete, refused, complete } state = State::incomplete;
  std::string error;
  httplib::Request req;
  size_t size = 0;
};
RequestFrame frame_request(const std::string& bytes, size_t max_head, size_t max_body);

// A complete HTTP response with the security headers and "Connection: close".
std::string simple_response(int status, const std::string& content_type, const std::string& body,
                            const httplib::Headers& extra = {});
std::string status_text(int status);

class ConnectionLoop {
 public:
  // `dispatch(fd, bytes, request_size, head)`: a whole request arrived (bytes may hold the
  // start of a pipelined one after request_size; `head` is its parsed request line and
  // headers); the callee owns fd and gives it back with adopt().
  using Dispatch = std::function<void(int fd, std::string bytes, size_t request_size,
                                      const httplib::Request& head)>;
  using OpenStream = std::function<StreamStart(const httplib::Request& req)>;
  // Whether a request head (already parsed) is for an event stream this loop serves.
  using IsStream = std::function<bool(const httplib::Request& req)>;

  ConnectionLoop(LoopOptions options, EventHub& hub, IsStream is_stream, OpenStream open,
                 Dispatch dispatch);
  ~ConnectionLoop();
  ConnectionLoop(const ConnectionLoop&) = delete;
  ConnectionLoop& operator=(const ConnectionLoop&) = delete;

  // Takes a connected socket (from the acceptor, or back from a worker with the bytes of
  // the next request it already holds). Any thread; closes fd once stopped.
  void adopt(int fd, std::string pending = "");
  // Closes every connection and joins the thread; idempotent.
  void stop();
  bool stopped() const { return stopping_; }
  size_t open_streams() const { return streams_; }

 private:
  struct Conn {
    std::string in;   // bytes of the request being read
    std::string out;  // bytes to send (event streams, final responses)
    bool stream = false;
    bool closing = false;   // close once `out` is sent
    bool draining = false;  // answered and shut down for writing; reading until EOF
    uint64_t cursor = 0;
    std::chrono::steady_clock::time_point deadline;  // request end / last write progress
    std::chrono::steady_clock::time_point last_sent;
  };

  void run();
  void take_adopted();
  void on_readable(int fd, Conn& c);
  void on_request_bytes(int fd, Conn& c);
  void flush(int fd, Conn& c);
  void fan_out();
  void tick();
  void close_conn(int fd);
  void answer_and_close(int fd, Conn& c, std::string response);
  void watch(int fd, const Conn& c, bool add);

  LoopOptions options_;
  EventHub& hub_;
  IsStream is_stream_;
  OpenStream open_stream_;
  Dispatch dispatch_;
  int epoll_ = -1;
  int wake_ = -1;  // eventfd: adoptions with bytes pending, hub events, stop
  std::mutex adopt_mutex_;
  struct Adopted {
    int fd;
    std::string pending;  // bytes of the next request a worker already read
    bool armed;           // in epoll already (nothing pending); no wake-up was sent
  };
  std::vector<Adopted> adopted_;
  std::unordered_map<int, Conn> conns_;
  std::atomic<bool> stopping_{false};
  std::atomic<size_t> streams_{0};
  std::atomic<bool> hub_changed_{false};
  uint64_t hub_seen_ = 0;
  std::chrono::steady_clock::time_point next_heartbeat_;
  std::thread thread_;
};

}  // namespace gwrl::server
