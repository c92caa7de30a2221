// Server set-up: access checks, logging, JSON error pages, event streams, static files,
// binding and shutdown.
// The API routes live in experiment_routes.cpp and episode_routes.cpp.
#include "server/http_server.h"

#include <httplib.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "server/access_policy.h"
#include "server/connection_loop.h"
#include "server/episode_registry.h"
#include "server/event_hub.h"
#include "server/http_util.h"
#include "server/httpd.h"
#include "server/web_assets.h"
#include "server/worker_pool.h"
#include "util/host_address.h"

#ifndef GWRL_VERSION
#define GWRL_VERSION "0.1.0"
#endif

namespace gwrl::server {

HttpServer::HttpServer(ApiBackend& backend, ServerOptions options)
    : backend_(backend),
      options_(std::move(options)),
      events_(std::make_unique<EventHub>()),
      episodes_(std::make_unique<EpisodeRegistry>()),
      http_(std::make_unique<Httpd>([this](int fd) { loop_->adopt(fd); })) {
  http_->set_payload_max_length(1 << 20);
  http_->set_keep_alive_max_count(1000);  // the loop, not httplib, closes idle connections
  // Advertised a second short of the loop's idle timeout, so clients close first.
  http_->set_keep_alive_timeout(std::max(1, options_.request_timeout_ms / 1000 - 1));
  http_->set_default_headers(security_headers());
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
  add_access_checks();
  http_->Get("/api/health", guarded([](const httplib::Request&, httplib::Response& res) {
               send_json(res, {{"ok", true}, {"version", GWRL_VERSION}});
             }));
  add_experiment_routes();
  add_episode_routes();
  add_static_routes();
}

namespace {

const char* kTokenPage =
    "<!doctype html><meta charset=utf-8><title>gwrl: token needed</title>"
    "<h1>This gwrl server needs its token</h1>"
    "<p>Open the address with <code>?token=...</code> that <code>gwrl serve</code> printed "
    "when it started (or the one you gave it with <code>--token</code> / <code>GWRL_TOKEN</code>)."
    "</p>";

bool is_api_path(const std::string& path) { return path == "/api" || path.rfind("/api/", 0) == 0; }

// GET /api/episodes/{id}/stream (episode_routes.cpp), by the decoded path as routed.
bool is_episode_stream(const httplib::Request& head) {
  static const std::string prefix = "/api/episodes/", suffix = "/stream";
  const std::string& p = head.path;
  return head.method == "GET" && p.size() > prefix.size() + suffix.size() &&
         p.rfind(prefix, 0) == 0 && p.compare(p.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

void HttpServer::add_access_checks() {
  // Before any route and before the body is read: a refused request changes nothing.
  http_->set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    const AccessVerdict v = policy_->check(req);
    if (v.status == 0) return httplib::Server::HandlerResponse::Unhandled;
    if (!v.redirect.empty()) {
      res.set_header("Set-Cookie", v.set_cookie);
      res.set_redirect(v.redirect, v.status);
      res.set_header("Cache-Control", "no-store");
    } else if (v.status == 401 && !is_api_path(req.path)) {
      res.status = 401;
      res.set_header("Cache-Control", "no-store");
      res.set_content(kTokenPage, "text/html; charset=utf-8");
    } else {
      send_error(res, v.status, v.message);
    }
    if (v.status == 401) res.set_header("WWW-Authenticate", "Bearer realm=\"gwrl\"");
    return httplib::Server::HandlerResponse::Handled;
  });
}

// /api/events: every backend event as SSE, written by the connection loop (no worker). A
// reconnecting EventSource sends Last-Event-ID and gets what it missed from the backlog.
StreamStart HttpServer::open_event_stream(const httplib::Request& req) {
  const auto refuse = [](int status, const std::string& message, httplib::Headers extra = {}) {
    json body = {{"error", message}, {"status", status}};
    return StreamStart{simple_response(status, "application/json",
                                       body.dump(-1, ' ', false, json::error_handler_t::replace),
                                       extra)};
  };
  const AccessVerdict v = policy_->check(req);
  if (v.status != 0) {
    httplib::Headers extra;
    if (v.status == 401) extra.emplace("WWW-Authenticate", "Bearer realm=\"gwrl\"");
    return refuse(v.status == 302 ? 400 : v.status, v.message, extra);
  }
  if (req.target.find('?') != std::string::npos) {
    httplib::Params query;
    httplib::detail::parse_query_text(req.target.substr(req.target.find('?') + 1), query);
    if (!query.empty())
      return refuse(400, "unknown query parameter '" + query.begin()->first + "'");
  }
  uint64_t after = events_->last_id();
  if (req.has_header("Last-Event-ID")) {
    try {
      size_t used = 0;
      const std::string text = req.get_header_value("Last-Event-ID");
      after = std::stoull(text, &used);
      if (used != text.size()) throw std::invalid_argument("trailing characters");
    } catch (const std::exception&) {
      return refuse(400, "Last-Event-ID must be a number");
    }
  }
  if (options_.log_requests) std::fprintf(stderr, "GET /api/events -> 200 (stream)\n");
  StreamStart start;
  start.stream = true;
  std::string first = "retry: 2000\n: connected\n\n";
  for (const auto& e : events_->wait_after(after, 0)) {
    first += EventHub::format(e);
    after = e.id;
  }
  start.cursor = after;
  char size[32];
  std::snprintf(size, sizeof size, "%zx\r\n", first.size());
  start.response = "HTTP/1.1 200 OK\r\n";
  for (const auto& [k, val] : security_headers()) start.response += k + ": " + val + "\r\n";
  start.response +=
      "Content-Type: text/event-stream\r\nCache-Control: no-store\r\n"
      "Transfer-Encoding: chunked\r\nConnection: keep-alive\r\n\r\n" +
      std::string(size) + first + "\r\n";
  return start;
}

void HttpServer::answer(int fd, std::string bytes, size_t request_size) {
  std::string rest;
  const bool keep = http_->answer(fd, std::move(bytes), request_size, rest,
                                  options_.request_timeout_ms, options_.request_timeout_ms);
  if (keep && !loop_->stopped()) {
    loop_->adopt(fd, std::move(rest));
  } else {
    ::shutdown(fd, SHUT_RDWR);
    ::close(fd);
  }
}

void HttpServer::add_static_routes() {
  http_->Get("/(.*)", [this](const httplib::Request& req, httplib::Response& res) {
    if (is_api_path(req.path)) {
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
  const std::string address = numeric_host(host);  // no name service in a static gwrl
  int bound = port;
  if (port == 0) {
    bound = http_->bind_to_any_port(address);
    if (bound <= 0) throw std::runtime_error("cannot bind " + host + " to a free port");
  } else if (!http_->bind_to_port(address, port)) {
    throw std::runtime_error("cannot bind " + host + ":" + std::to_string(port) +
                             " (in use, or a bad address?)");
  }
  http_->set_backlog(1024);
  AccessOptions access;
  access.token = options_.token;
  access.allowed_hosts = options_.allowed_hosts;
  access.bound_host = host;
  access.port = bound;
  policy_ = std::make_unique<AccessPolicy>(access);
  workers_ = std::make_unique<WorkerPool>(options_.threads);
  // A live episode stream holds its thread while it lasts (it steps and sleeps between
  // frames), so streams get a pool of their own and never take an API worker; the one
  // thread beyond the stream limit answers the 503s and errors of the stream route.
  stream_workers_ = std::make_unique<WorkerPool>(std::max(1, options_.episode_streams) + 1);
  LoopOptions loop;
  loop.request_timeout_ms = options_.request_timeout_ms;
  loop.heartbeat_ms = options_.heartbeat_ms;
  loop_ = std::make_unique<ConnectionLoop>(
      loop, *events_,
      [](const httplib::Request& req) { return req.method == "GET" && req.path == "/api/events"; },
      [this](const httplib::Request& req) { return open_event_stream(req); },
      [this](int fd, std::string bytes, size_t request_size, const httplib::Request& head) {
        WorkerPool& pool = is_episode_stream(head) ? *stream_workers_ : *workers_;
        pool.enqueue([this, fd, bytes = std::move(bytes), request_size]() mutable {
          answer(fd, std::move(bytes), request_size);
        });
      });
  return bound;
}

std::string HttpServer::token_cookie() const { return policy_ ? policy_->cookie_name() : ""; }

size_t HttpServer::open_event_streams() const { return loop_ ? loop_->open_streams() : 0; }

void HttpServer::run() {
  if (!loop_) throw std::logic_error("HttpServer::run() before bind()");
  http_->listen_after_bind();
}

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
  events_->close();  // episode streams on workers end at their next step
  http_->stop();     // no new connections
  if (background_.joinable()) background_.join();
  if (loop_) loop_->stop();            // closes idle connections and event streams
  if (workers_) workers_->shutdown();  // answers what is queued; their sockets then close
  if (stream_workers_) stream_workers_->shutdown();
}

}  // namespace gwrl::server
