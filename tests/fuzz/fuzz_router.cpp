// libFuzzer target: every API route's path and body through the server's router,
// in-process: the request is framed as the connection loop frames it, then answered by
// HttpServer::answer() over a socketpair (the access checks, httplib's parser, the
// routes and the real pipeline backend on a scratch data directory, which stores the
// experiments it is sent but runs none). Input: byte 0 even: the rest is a raw request;
// odd: byte 1 picks a route, the text up to the first newline fills its {id} / query,
// the rest is the JSON body.
#include <sys/socket.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include "server/connection_loop.h"
#include "server/http_server.h"
#include "server/pipeline_backend.h"

namespace {

using namespace gwrl::server;

struct Route {
  const char* method;
  const char* path;  // "{}" takes the fuzzed parameter
};

constexpr Route kRoutes[] = {
    {"GET", "/api/health"},
    {"GET", "/api/options"},
    {"GET", "/api/experiments"},
    {"POST", "/api/experiments"},
    {"GET", "/api/experiments/{}"},
    {"POST", "/api/experiments/{}/cancel"},
    {"DELETE", "/api/experiments/{}"},
    {"GET", "/api/experiments/{}/stages"},
    {"GET", "/api/experiments/1/metrics?stage={}"},
    {"GET", "/api/experiments/{}/metrics"},
    {"GET", "/api/experiments/{}/artifacts"},
    {"GET", "/api/experiments/1/artifacts/{}"},
    {"GET", "/api/experiments/{}/results"},
    {"GET", "/api/experiments/{}/results.csv"},
    {"GET", "/api/policies?experiment={}"},
    {"POST", "/api/episodes"},
    {"GET", "/api/episodes/{}"},
    {"POST", "/api/episodes/{}/step"},
    {"DELETE", "/api/episodes/{}"},
    {"GET", "/api/episodes/{}/stream?interval_ms=0"},
    {"GET", "/{}"},
    // The dashboard's export, latent and estimate routes, after the seeded corpus's ones
    // (tests/fuzz/make_seeds.py numbers routes by position).
    {"GET", "/api/experiments/{}/metrics.csv"},
    {"GET", "/api/experiments/1/metrics?full=true&stage={}"},
    {"GET", "/api/experiments/{}/results/seeds"},
    {"GET", "/api/experiments/{}/results/seeds.csv"},
    {"GET", "/api/experiments/1/stages/{}/evaluation"},
    {"GET", "/api/experiments/1/stages/{}/latents?item=0"},
    {"GET", "/api/experiments/1/stages/1/latents?item={}"},
    {"POST", "/api/experiments/1/stages/{}/decode"},
    {"POST", "/api/estimate"},
    // The live episode's sensor controls (appended as well).
    {"POST", "/api/episodes/{}/sensors"},
};

struct Harness {
  std::filesystem::path dir;
  std::unique_ptr<ApiBackend> backend;
  std::unique_ptr<HttpServer> http;
  Harness() {
    dir =
        std::filesystem::temp_directory_path() / ("gwrl_fuzz_router_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    BackendOptions b;
    b.data_dir = dir.string();
    b.run_experiments = false;
    backend = make_pipeline_backend(b);
    ServerOptions s;
    s.threads = 1;
    s.request_timeout_ms = 200;
    http = std::make_unique<HttpServer>(*backend, s);
    http->bind("127.0.0.1", 0);  // sets up the access policy; never accepts
  }
};

std::string build_request(const uint8_t* data, size_t size) {
  const Route& r = kRoutes[data[0] % (sizeof kRoutes / sizeof kRoutes[0])];
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  const size_t nl = text.find('\n');
  const std::string param = text.substr(0, nl);
  const std::string body = nl == std::string::npos ? "" : text.substr(nl + 1);
  std::string path = r.path;
  if (const size_t at = path.find("{}"); at != std::string::npos) path.replace(at, 2, param);
  return std::string(r.method) + " " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\n" +
         "Content-Type: application/json\r\nConnection: close\r\nContent-Length: " +
         std::to_string(body.size()) + "\r\n\r\n" + body;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Harness harness;
  if (size < 2) return 0;
  const std::string bytes = (data[0] & 1)
                                ? build_request(data + 1, size - 1)
                                : std::string(reinterpret_cast<const char*>(data + 1), size - 1);
  RequestFrame frame = frame_request(bytes, 16 * 1024, 1 << 20);
  if (frame.state != RequestFrame::State::complete) return 0;
  if (frame.req.method == "GET" && frame.req.path == "/api/events")
    return 0;  // the loop's, not a route
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM, 0, fds) != 0) return 0;
  const int big = 8 << 20;
  ::setsockopt(fds[0], SOL_SOCKET, SO_SNDBUF, &big, sizeof big);
  // Drain the response as it comes, so a large one never blocks the writer.
  std::thread reader([fd = fds[1]] {
    char buf[65536];
    while (::recv(fd, buf, sizeof buf, 0) > 0) {
    }
  });
  ::shutdown(fds[1], SHUT_WR);
  harness.http->answer(fds[0], bytes, frame.size);  // closes fds[0] or hands it to the loop
  reader.join();
  ::close(fds[1]);
  return 0;
}
