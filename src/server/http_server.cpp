// Server set-up: thread pool, logging, JSON error pages, static files and shutdown.
// The API routes live in experiment_routes.cpp and episode_routes.cpp.
#include "server/http_server.h"

#include <httplib.h>

#include <cstdio>
#include <stdexcept>

#include "server/episode_registry.h"
#include "server/event_hub.h"
#include "server/http_util.h"
#include "server/web_assets.h"

#ifndef GWRL_VERSION
#define GWRL_VERSION "0.1.0"
#endif

namespace gwrl::server {

HttpServer::HttpServer(ApiBackend& backend, ServerOptions options)
    : backend_(backend),
      options_(std::move(options)),
      http_(std::make_unique<httplib::Server>()),
      events_(std::make_unique<EventHub>()),
      episodes_(std::make_unique<EpisodeRegistry>()) {
  const int threads = options_.threads;
  http_->new_task_queue = [threads] { return new httplib::ThreadPool(size_t(threads)); };
  http_->set_payload_max_length(1 << 20);
  http_->set_keep_alive_timeout(2);  // so stop() never waits long for idle connections
  if (options_.log_requests)
    http_->set_logger([](const httplib::Request& req, const httplib::Response& res) {
      std::fprintf(stderr, "%s %s -> %d\n", req.method.c_str(), req.path.c_str(), res.status);
    });
  // Anything that reaches here without a body (no route, bad method) gets a JSON one.
  http_->set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    const std::string what = res.status == 404 ? "no such resource: " + req.method + " " + req.path
                                               : "request failed: " + req.method + " " + req.path;
    send_error(res, res.status, what);
  });
  http_->set_exception_handler(
      [](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
        std::string what = "internal error";
        try {
          if (ep) std::rethrow_exception(ep);
        } catch (const std::exception& e) {
          what += std::string(": ") + e.what();
        } catch (...) {
        }
        send_error(res, 500, what);
      });
  backend_.set_event_sink([hub = events_.get()](const std::string& type, const json& data) {
    hub->publish(type, data.dump());
  });
  add_routes();
}

HttpServer::~HttpServer() {
  stop();
  backend_.set_event_sink(nullptr);
}

void HttpServer::add_routes() {
  http_->Get("/api/health", guarded([](const httplib::Request&, httplib::Response& res) {
               send_json(res, {{"ok", true}, {"version", GWRL_VERSION}});
             }));
  add_experiment_routes();
  add_episode_routes();
  add_event_routes();
  add_static_routes();
}

void HttpServer::add_event_routes() {
  // Every backend event, as SSE. A reconnecting EventSource sends Last-Event-ID and gets
  // what it missed from the backlog.
  http_->Get("/api/events", guarded([this](const httplib::Request& req, httplib::Response& res) {
               check_query_params(req, {});
               uint64_t after = events_->last_id();
               if (req.has_header("Last-Event-ID")) {
                 try {
                   after = std::stoull(req.get_header_value("Last-Event-ID"));
                 } catch (const std::exception&) {
                   throw ApiError(400, "Last-Event-ID must be a number");
                 }
               }
               res.set_header("Cache-Control", "no-store");
               const int heartbeat = options_.heartbeat_ms;
               auto cursor = std::make_shared<uint64_t>(after);
               auto hello = std::make_shared<bool>(false);
               res.set_chunked_content_provider(
                   "text/event-stream",
                   [hub = events_.get(), cursor, hello, heartbeat](size_t, httplib::DataSink& sink) {
                     if (!*hello) {
                       *hello = true;
                       const std::string open = "retry: 2000\n: connected\n\n";
                       return sink.write(open.data(), open.size());
                     }
                     if (hub->closed()) {
                       sink.done();
                       return true;
                     }
                     const auto batch = hub->wait_after(*cursor, heartbeat);
                     std::string out;
                     for (const auto& e : batch) {
                       out += EventHub::format(e);
                       *cursor = e.id;
                     }
                     if (out.empty()) out = ": keep-alive\n\n";
                     return sink.write(out.data(), out.size());
                   });
             }));
}

void HttpServer::add_static_routes() {
  http_->Get("/(.*)", [this](const httplib::Request& req, httplib::Response& res) {
    if (req.path.rfind("/api/", 0) == 0 || req.path == "/api") {
      send_error(res, 404, "no such API endpoint: GET " + req.path);
      return;
    }
    const auto file = find_static_file(req.path, options_.web_root);
    if (!file) {
      send_error(res, 404, "no such file: " + req.path);
      return;
    }
    res.set_header("Cache-Control", options_.web_root.empty() ? "max-age=60" : "no-store");
    res.set_content(file->body, file->mime);
  });
}

int HttpServer::bind(const std::string& host, int port) {
  if (port < 0 || port > 65535) throw std::invalid_argument("port must be in 0..65535");
  if (port == 0) {
    const int bound = http_->bind_to_any_port(host);
    if (bound <= 0) throw std::runtime_error("cannot bind " + host + " to a free port");
    return bound;
  }
  if (!http_->bind_to_port(host, port))
    throw std::runtime_error("cannot bind " + host + ":" + std::to_string(port) +
                             " (in use, or a bad address?)");
  return port;
}

void HttpServer::run() { http_->listen_after_bind(); }

int HttpServer::start_background(const std::string& host, int port) {
  const int bound = bind(host, port);
  background_ = std::thread([this] { run(); });
  while (!http_->is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  return bound;
}

void HttpServer::stop() {
  std::lock_guard lock(stop_mutex_);
  if (stopped_) return;
  stopped_ = true;
  events_->close();
  http_->stop();
  if (background_.joinable()) background_.join();
}

}  // namespace gwrl::server
