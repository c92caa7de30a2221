// The dashboard's HTTP server: the JSON API of docs/api.md under /api/, server-sent
// events for live pages, and the web/ files (embedded, or from --web-root) everywhere
// else. Built on cpp-httplib; one thread per connection from a pool.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "server/api_backend.h"

namespace httplib {
class Server;
}

namespace gwrl::server {

class EventHub;
class EpisodeRegistry;

struct ServerOptions {
  std::string web_root;        // empty: the embedded files
  int threads = 32;            // connections served at once (each SSE stream holds one)
  int heartbeat_ms = 15000;    // SSE comment lines that keep idle streams open
  bool log_requests = false;   // one stderr line per request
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

 private:
  void add_routes();
  void add_experiment_routes();
  void add_episode_routes();
  void add_event_routes();
  void add_static_routes();

  ApiBackend& backend_;
  ServerOptions options_;
  std::unique_ptr<httplib::Server> http_;
  std::unique_ptr<EventHub> events_;
  std::unique_ptr<EpisodeRegistry> episodes_;
  std::thread background_;
  std::mutex stop_mutex_;  // a second stop() waits until the first is done
  bool stopped_ = false;
};

}  // namespace gwrl::server
