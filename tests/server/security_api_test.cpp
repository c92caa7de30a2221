// The access checks and the connection loop on a live server (docs/security.md): forged
// and cross-site requests change nothing, foreign Host names are refused, a token server
// wants its token, every response carries the security headers, and hundreds of event
// streams and idle or half-open connections leave /api/health answering.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <thread>
#include <vector>

#include "server/server_fixture.h"

namespace gwrl::server::testing {
namespace {

size_t experiment_count(httplib::Client& c) {
  return parse(c.Get("/api/experiments"))["experiments"].size();
}

void expect_security_headers(const httplib::Result& r) {
  ASSERT_TRUE(r);
  EXPECT_NE(r->get_header_value("Content-Security-Policy").find("frame-ancestors 'none'"),
            std::string::npos);
  EXPECT_EQ(r->get_header_value("X-Content-Type-Options"), "nosniff");
  EXPECT_EQ(r->get_header_value("Referrer-Policy"), "no-referrer");
}

// A raw TCP connection to the server, for what httplib::Client cannot do (half a request).
struct RawConn {
  int fd = -1;
  explicit RawConn(int port, const std::string& send_first = "") {
    fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(uint16_t(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      ::close(fd);
      fd = -1;
    } else if (!send_first.empty()) {
      [[maybe_unused]] auto n = ::send(fd, send_first.data(), send_first.size(), MSG_NOSIGNAL);
    }
  }
  ~RawConn() {
    if (fd >= 0) ::close(fd);
  }
  // What arrives within `ms`; "" on timeout, "<closed>" when the server closed.
  std::string read_some(int ms) const {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, ms) <= 0) return "";
    char buf[4096];
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    return n <= 0 ? "<closed>" : std::string(buf, size_t(n));
  }
};

TEST(SecurityApi, CrossSiteAndNonJsonStateChangesAreRefused) {
  auto& server = shared_server();
  auto c = server.client();
  const size_t before = experiment_count(c);
  const std::string body = tiny_experiment_request("csrf").dump();
  // The request any web page can send without a CORS preflight.
  expect_json_error(c.Post("/api/experiments", body, "text/plain"), 403);
  expect_json_error(c.Post("/api/experiments", body, "application/x-www-form-urlencoded"), 403);
  httplib::Headers evil = {{"Origin", "http://evil.example"}};
  expect_json_error(c.Post("/api/experiments", evil, body, "application/json"), 403);
  httplib::Headers cross = {{"Sec-Fetch-Site", "cross-site"}};
  expect_json_error(c.Post("/api/experiments", cross, body, "application/json"), 403);
  expect_json_error(c.Delete("/api/experiments/x"), 403);
  expect_json_error(c.Post("/api/episodes/ep1/step"), 403);
  expect_json_error(c.Post("/api/episodes/ep1/sensors", "{}", "text/plain"), 403);
  expect_json_error(c.Post("/api/episodes/ep1/sensors", evil, "{}", "application/json"), 403);
  EXPECT_EQ(experiment_count(c), before);
  // Same origin passes the guard (and reaches the route: 404 for the unknown id).
  httplib::Headers same = {{"Origin", "http://127.0.0.1:" + std::to_string(server.port)},
                           {"Sec-Fetch-Site", "same-origin"}};
  expect_json_error(c.Post("/api/experiments/nosuch/cancel", same, "", "application/json"), 404);
}

TEST(SecurityApi, ForeignHostIsRefusedEverywhere) {
  auto& server = shared_server();
  auto c = server.client();
  for (const char* path : {"/api/health", "/api/experiments", "/", "/api/events"}) {
    httplib::Headers h = {{"Host", "evil.example:" + std::to_string(server.port)}};
    auto r = c.Get(path, h);
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 403) << path << " " << r->body;
    expect_security_headers(r);
  }
  httplib::Headers local = {{"Host", "localhost:" + std::to_string(server.port)}};
  EXPECT_EQ(c.Get("/api/health", local)->status, 200);
}

TEST(SecurityApi, EveryResponseCarriesSecurityHeaders) {
  auto& server = shared_server();
  auto c = server.client();
  expect_security_headers(c.Get("/api/health"));
  expect_security_headers(c.Get("/"));
  expect_security_headers(c.Get("/js/app.js"));
  expect_security_headers(c.Get("/api/nosuch"));
  expect_security_headers(c.Get("/nosuch.html"));
  expect_security_headers(c.Post("/api/experiments", "x", "text/plain"));
  expect_security_headers(c.Post("/api/experiments", "{", "application/json"));
  // The event stream, which the connection loop answers itself.
  RawConn events(server.port, "GET /api/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  std::string head;
  for (int i = 0; i < 20 && head.find("\r\n\r\n") == std::string::npos; ++i)
    head += events.read_some(500);
  EXPECT_EQ(head.rfind("HTTP/1.1 200", 0), 0u) << head;
  EXPECT_NE(head.find("Content-Security-Policy: "), std::string::npos) << head;
  EXPECT_NE(head.find("X-Content-Type-Options: nosniff"), std::string::npos) << head;
  EXPECT_NE(head.find("text/event-stream"), std::string::npos) << head;
}

TEST(SecurityApi, TokenServerWantsItsToken) {
  ServerOptions options;
  options.token = "0123456789abcdef0123456789abcdef";
  LiveServer server("", options);
  auto c = server.client();
  expect_json_error(c.Get("/api/experiments"), 401);
  EXPECT_EQ(c.Get("/api/experiments")->get_header_value("WWW-Authenticate").rfind("Bearer", 0), 0u);
  EXPECT_EQ(c.Get("/")->status, 401);
  EXPECT_EQ(c.Get("/?token=nope")->status, 401);
  expect_security_headers(c.Get("/"));
  EXPECT_EQ(c.Get("/api/health")->status, 200);  // health checks need no token
  httplib::Headers evil = {{"Host", "evil.example"}};
  EXPECT_EQ(c.Get("/api/health", evil)->status, 403);  // but do need a good Host

  httplib::Headers bearer = {{"Authorization", "Bearer " + options.token}};
  EXPECT_EQ(c.Get("/api/experiments", bearer)->status, 200);
  httplib::Headers wrong = {{"Authorization", "Bearer " + options.token + "0"}};
  EXPECT_EQ(c.Get("/api/experiments", wrong)->status, 401);
  // State changes want it too (the sensor controls as every other POST).
  expect_json_error(c.Post("/api/episodes/ep1/sensors", "{}", "application/json"), 401);
  expect_json_error(c.Post("/api/episodes/ep1/sensors", bearer, "{}", "application/json"), 404);

  // The printed URL: its token becomes an HttpOnly, SameSite=Strict cookie.
  auto traded = c.Get("/?token=" + options.token);
  ASSERT_TRUE(traded);
  EXPECT_EQ(traded->status, 302);
  EXPECT_EQ(traded->get_header_value("Location"), "/");
  const std::string cookie = traded->get_header_value("Set-Cookie");
  EXPECT_NE(cookie.find("HttpOnly"), std::string::npos) << cookie;
  EXPECT_NE(cookie.find("SameSite=Strict"), std::string::npos) << cookie;
  const std::string pair = cookie.substr(0, cookie.find(';'));
  EXPECT_EQ(pair, server.http->token_cookie() + "=" + options.token);
  httplib::Headers with_cookie = {{"Cookie", pair}};
  EXPECT_EQ(c.Get("/", with_cookie)->status, 200);
  EXPECT_EQ(c.Get("/api/experiments", with_cookie)->status, 200);

  // The event stream checks the same way.
  RawConn refused(server.port, "GET /api/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  EXPECT_EQ(refused.read_some(5000).rfind("HTTP/1.1 401", 0), 0u);
  RawConn admitted(server.port,
                   "GET /api/events HTTP/1.1\r\nHost: 127.0.0.1\r\nCookie: " + pair + "\r\n\r\n");
  EXPECT_EQ(admitted.read_some(5000).rfind("HTTP/1.1 200", 0), 0u);
}

// The exhaustion the issue measured: 40 event streams, or 128 half-sent requests, used to
// leave /api/health unanswered for 10 s. Now they cost no worker thread.
TEST(SecurityApi, StreamsAndSlowClientsLeaveHealthAnswering) {
  ServerOptions options;
  options.request_timeout_ms = 1500;
  LiveServer server("", options);
  std::vector<std::unique_ptr<RawConn>> held;
  for (int i = 0; i < 256; ++i)
    held.push_back(std::make_unique<RawConn>(
        server.port, "GET /api/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"));
  for (int i = 0; i < 64; ++i)
    held.push_back(std::make_unique<RawConn>(server.port, "GET /api/health HTTP/1.1\r\nHo"));
  for (int i = 0; i < 64; ++i)
    held.push_back(std::make_unique<RawConn>(
        server.port,
        "POST /api/experiments HTTP/1.1\r\nHost: 127.0.0.1\r\n"
        "Content-Type: application/json\r\nContent-Length: 1000\r\n\r\n{"));
  for (int i = 0; i < 64; ++i) held.push_back(std::make_unique<RawConn>(server.port));
  for (const auto& h : held) ASSERT_GE(h->fd, 0);
  EXPECT_EQ(held[255]->read_some(5000).rfind("HTTP/1.1 200", 0), 0u);

  auto c = server.client();
  for (int i = 0; i < 5; ++i) {
    auto r = c.Get("/api/health");
    ASSERT_TRUE(r) << httplib::to_string(r.error());
    EXPECT_EQ(r->status, 200);
  }
  // The slow ones are dropped after the request timeout; the streams stay.
  const std::string slow = held[256]->read_some(5000);
  EXPECT_EQ(slow, "<closed>");
  const std::string slow_body = held[256 + 64]->read_some(5000);
  EXPECT_EQ(slow_body, "<closed>");
  EXPECT_EQ(server.http->open_event_streams(), 256u);
}

TEST(SecurityApi, OversizedAndMalformedRequestsGetErrors) {
  auto& server = shared_server();
  auto c = server.client();
  RawConn big(server.port, "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX: " + std::string(20000, 'a'));
  EXPECT_EQ(big.read_some(5000).rfind("HTTP/1.1 431", 0), 0u);
  RawConn huge(server.port,
               "POST /api/experiments HTTP/1.1\r\nHost: 127.0.0.1\r\n"
               "Content-Type: application/json\r\nContent-Length: 2000000\r\n\r\n");
  EXPECT_EQ(huge.read_some(5000).rfind("HTTP/1.1 413", 0), 0u);
  RawConn chunked(server.port,
                  "POST /api/experiments HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                  "Transfer-Encoding: chunked\r\n\r\n");
  const std::string chunked_answer = chunked.read_some(5000);
  EXPECT_EQ(chunked_answer.rfind("HTTP/1.1 411", 0), 0u) << chunked_answer;
  EXPECT_NE(chunked_answer.find("{\"error\":\"send the body with a Content-Length"),
            std::string::npos)
      << chunked_answer;
  // A body with no length at all: the API's JSON error, not a parse of the body as the
  // next request; nothing is created.
  const size_t before = experiment_count(c);
  RawConn unsized(server.port,
                  "POST /api/experiments HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                  "Content-Type: application/json\r\n\r\n" +
                      tiny_experiment_request("unsized").dump());
  const std::string unsized_answer = unsized.read_some(5000);
  EXPECT_EQ(unsized_answer.rfind("HTTP/1.1 411", 0), 0u) << unsized_answer;
  EXPECT_NE(unsized_answer.find("Content-Type: application/json"), std::string::npos);
  EXPECT_NE(unsized_answer.find("{\"error\":\"POST needs a Content-Length header"),
            std::string::npos)
      << unsized_answer;
  EXPECT_EQ(unsized.read_some(5000), "<closed>");
  EXPECT_EQ(experiment_count(c), before);
  RawConn garbage(server.port, "\x01\x02\x03 nonsense\r\n\r\n");
  EXPECT_EQ(garbage.read_some(5000).rfind("HTTP/1.1 400", 0), 0u);
  // Pipelined keep-alive requests are answered in order on one connection.
  RawConn pipelined(server.port,
                    "GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"
                    "GET /api/nosuch HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  std::string both;
  for (int i = 0; i < 20 && both.find("HTTP/1.1 404") == std::string::npos; ++i)
    both += pipelined.read_some(500);
  EXPECT_EQ(both.rfind("HTTP/1.1 200", 0), 0u) << both;
  EXPECT_NE(both.find("HTTP/1.1 404"), std::string::npos) << both;
  EXPECT_EQ(c.Get("/api/health")->status, 200);
}

}  // namespace
}  // namespace gwrl::server::testing
