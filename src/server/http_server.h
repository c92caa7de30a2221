// The dashboard's HTTP server: the JSON API of docs/api.md under /api/, server-sent
// events for live pages, and the web/ files (embedded, or from --web-root) everywhere
// else. cpp-httplib routes and answers requests on a few workers; a connection loop
// (connection_loop.h) reads every request whole first and writes the event streams, and
// an access policy (access_policy.h) vets each request before any route runs.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "server/api_backend.h"

namespace httplib {
struct Request;
}

namespace gwrl::server {

class EventHub;
class EpisodeRegistry;
class Httpd;
class ConnectionLoop;
class WorkerPool;
class AccessPolicy;
struct StreamStart;

struct ServerOptions {
  std::string web_root;           // empty: the embedded files
  int threads = 8;                // requests answered at once (event streams need none)
  int episode_streams = 4;        // live episode streams at once, each on a thread of its own
  int heartbeat_ms = 15000;       // SSE comment lines that keep idle streams open
  int request_timeout_ms = 5000;  // a client must send a whole request within this
  bool log_requests = false;      // one stderr line per request
  std::string token;              // required on every request but /api/health when not empty
  std::vector<std::string> allowed_hosts;  // Host names served besides loopback and IPs
};

class HttpServer {
 public:
  HttpServer(ApiBackend& backend, ServerOptions options);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds; port 0 picks a free one. Returns the bound port; throws on failure.
  int bind(const std::string& host, int port);
  // Serves until stop() (blocking).
  void run();
  // bind() + run() on a background thread (tests).
  int start_background(const std::string& host, int port);
  // Ends the event streams, stops accepting and waits for the pool; idempotent.
  void stop();
  // The cookie a browser gets for the token (named after the port; set by bind()).
  std::string token_cookie() const;
  // Event streams open now (tests, load figures).
  size_t open_event_streams() const;
  // Answers one complete request (bytes[0, request_size)) on the connected socket fd and
  // gives the connection back to the loop or closes it. Workers call it; so does the
  // router fuzzer, in-process.
  void answer(int fd, std::string bytes, size_t request_size);

 private:
  void add_routes();
  void add_experiment_routes();
  void add_episode_routes();
  void add_static_routes();
  void add_access_checks();
  StreamStart open_event_stream(const httplib::Request& req);

  ApiBackend& backend_;
  ServerOptions options_;
  std::unique_ptr<EventHub> events_;
  std::unique_ptr<EpisodeRegistry> episodes_;
  std::unique_ptr<AccessPolicy> policy_;  // set by bind(), which knows host and port
  std::unique_ptr<Httpd> http_;
  std::unique_ptr<WorkerPool> workers_;
  std::unique_ptr<WorkerPool> stream_workers_;  // live episode streams, never an API worker
  std::unique_ptr<ConnectionLoop> loop_;
  std::atomic<int> episode_streams_{0};
  std::thread background_;
  std::mutex stop_mutex_;  // a second stop() waits until the first is done
  bool stopped_ = false;
};

}  // namespace gwrl::server
