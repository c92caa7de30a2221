// Live episode streams against the API's request workers: with every episode stream the
// server allows open (each steps its episode on a thread of its own for as long as it
// lasts) and the request workers all busy but one, /api/health still answers, one more
// stream gets the 503 JSON error, and the streams keep sending frames. A backend with an
// endless episode and a gated route makes the occupancy exact, so nothing here is timed.
// A stream its client closes stops stepping and frees its place.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "server/http_server.h"

namespace gwrl::server::testing {
namespace {

class EndlessEpisode final : public EpisodeSession {
 public:
  json info() const override { return {{"policy", "1"}, {"modality", "attr"}}; }
  json frame() const override { return {{"step", step_}, {"done", false}}; }
  json step() override {
    ++step_;
    return frame();
  }
  bool done() const override { return false; }
  json set_sensors(const json&) override { return frame(); }

 private:
  int step_ = 0;
};

// Endless episodes; GET /api/experiments waits at a gate the test opens.
class GatedBackend final : public ApiBackend {
 public:
  json list_experiments() override {
    std::unique_lock lock(mutex_);
    ++waiting_;
    changed_.notify_all();
    changed_.wait(lock, [&] { return open_; });
    --waiting_;
    return json::array();
  }
  std::unique_ptr<EpisodeSession> start_episode(const json&) override {
    return std::make_unique<EndlessEpisode>();
  }
  // How many calls wait at the gate once `n` do, or after `ms` without.
  int wait_until_waiting(int n, int ms) {
    std::unique_lock lock(mutex_);
    changed_.wait_for(lock, std::chrono::milliseconds(ms), [&] { return waiting_ >= n; });
    return waiting_;
  }
  void open_gate() {
    std::lock_guard lock(mutex_);
    open_ = true;
    changed_.notify_all();
  }

  json options() override { return json::object(); }
  json create_experiment(const json&) override { throw ApiError(404, "none"); }
  json estimate(const json&) override { throw ApiError(404, "none"); }
  json get_experiment(const std::string&) override { throw ApiError(404, "none"); }
  json cancel_experiment(const std::string&) override { throw ApiError(404, "none"); }
  void remove_experiment(const std::string&) override { throw ApiError(404, "none"); }
  json stages(const std::string&) override { throw ApiError(404, "none"); }
  json metrics(const std::string&, const std::string&, bool) override {
    throw ApiError(404, "none");
  }
  std::string metrics_csv(const std::string&, const std::string&) override {
    throw ApiError(404, "none");
  }
  json evaluation(const std::string&, const std::string&) override { throw ApiError(404, "none"); }
  json artifacts(const std::string&) override { throw ApiError(404, "none"); }
  Blob artifact(const std::string&, const std::string&) override { throw ApiError(404, "none"); }
  json results(const std::string&) override { throw ApiError(404, "none"); }
  std::string results_csv(const std::string&) override { throw ApiError(404, "none"); }
  json seed_results(const std::string&) override { throw ApiError(404, "none"); }
  std::string seed_results_csv(const std::string&) override { throw ApiError(404, "none"); }
  json latent_item(const std::string&, const std::string&, int64_t) override {
    throw ApiError(404, "none");
  }
  json latent_decode(const std::string&, const std::string&, const json&) override {
    throw ApiError(404, "none");
  }
  json policies() override { return json::array(); }
  void set_event_sink(EventSink) override {}

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  int waiting_ = 0;
  bool open_ = false;
};

// A raw connection that sends one request and reads what comes back.
struct Conn {
  int fd = -1;
  Conn(int port, const std::string& request) {
    fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(uint16_t(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) [[maybe_unused]]
      auto n = ::send(fd, request.data(), request.size(), MSG_NOSIGNAL);
  }
  ~Conn() { ::close(fd); }
  // Reads until `needle` has arrived or `ms` pass without a byte; returns all read.
  std::string read_until(const std::string& needle, int ms = 30000) {
    std::string got;
    char buf[4096];
    while (got.find(needle) == std::string::npos) {
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, ms) <= 0) break;
      const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
      if (n <= 0) break;
      got.append(buf, size_t(n));
    }
    return got;
  }
};

std::string get(const std::string& target) {
  return "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
}

// Starts an episode; returns its id ("" on failure, with the answer in *answer).
std::string start_episode(int port, std::string* answer) {
  const std::string body = R"({"policy": "1", "modality": "attr"})";
  Conn c(port,
         "POST /api/episodes HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
         "Content-Length: " +
             std::to_string(body.size()) + "\r\n\r\n" + body);
  *answer = c.read_until("}}");
  if (answer->rfind("HTTP/1.1 201", 0) != 0) return "";
  return json::parse(answer->substr(answer->find("\r\n\r\n") + 4))["id"];
}

TEST(EpisodeStreams, OpenStreamsAndBusyWorkersLeaveHealthAnswering) {
  GatedBackend backend;
  ServerOptions options;
  options.threads = 8;
  HttpServer server(backend, options);
  const int port = server.start_background("127.0.0.1", 0);
  struct OpenGateAtExit {  // a failed check must not leave workers waiting for stop()
    GatedBackend& backend;
    ~OpenGateAtExit() { backend.open_gate(); }
  } open_at_exit{backend};

  // Every episode stream the server allows, each on its own episode.
  constexpr int kStreams = 4;
  std::vector<std::unique_ptr<Conn>> streams;
  for (int i = 0; i < kStreams; ++i) {
    std::string created;
    const std::string id = start_episode(port, &created);
    ASSERT_FALSE(id.empty()) << created;
    streams.push_back(
        std::make_unique<Conn>(port, get("/api/episodes/" + id + "/stream?interval_ms=20")));
    // Two frames: the stream is live and stepping.
    const std::string head = streams.back()->read_until("\"step\":1");
    ASSERT_EQ(head.rfind("HTTP/1.1 200", 0), 0u) << head;
  }

  // All request workers but one held by a route that waits.
  std::vector<std::unique_ptr<Conn>> busy;
  for (int i = 0; i < options.threads - 1; ++i)
    busy.push_back(std::make_unique<Conn>(port, get("/api/experiments")));
  EXPECT_EQ(backend.wait_until_waiting(options.threads - 1, 10000), options.threads - 1)
      << "requests that reached a worker: the others wait behind the episode streams";

  // The last worker answers health; with the streams on the request workers it would wait
  // for the gate, which opens only after this.
  Conn health(port, get("/api/health"));
  const std::string ok = health.read_until("}", 10000);
  EXPECT_EQ(ok.rfind("HTTP/1.1 200", 0), 0u) << ok;
  EXPECT_NE(ok.find("\"ok\":true"), std::string::npos) << ok;

  // One stream more than allowed: refused with the API's error, not queued.
  std::string extra;
  const std::string extra_id = start_episode(port, &extra);
  ASSERT_FALSE(extra_id.empty()) << extra;
  Conn refused(port, get("/api/episodes/" + extra_id + "/stream"));
  const std::string refusal = refused.read_until("}");
  EXPECT_EQ(refusal.rfind("HTTP/1.1 503", 0), 0u) << refusal;
  EXPECT_NE(refusal.find("too many live episode streams"), std::string::npos) << refusal;

  backend.open_gate();
  for (auto& b : busy) {
    const std::string r = b->read_until("[]}");
    EXPECT_EQ(r.rfind("HTTP/1.1 200", 0), 0u) << r;
  }
  // The streams went on stepping meanwhile.
  for (auto& s : streams) EXPECT_NE(s->read_until("event: frame"), "");

  // Closing a stream frees its place: a new one is admitted.
  streams.pop_back();
  std::string reopened;
  for (int attempt = 0; attempt < 100; ++attempt) {
    Conn again(port, get("/api/episodes/" + extra_id + "/stream?interval_ms=20"));
    reopened = again.read_until("\r\n\r\n");
    if (reopened.rfind("HTTP/1.1 200", 0) == 0) {
      reopened += again.read_until("\"step\":1");
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the closed one winds down
  }
  EXPECT_EQ(reopened.rfind("HTTP/1.1 200", 0), 0u) << reopened;
  EXPECT_NE(reopened.find("\"step\":1"), std::string::npos) << reopened;
  server.stop();
}

// A stream whose client goes away stops stepping its episode and gives its place back at
// once. One stream allowed, frames 5 s apart: the client reads the first frame (step 0)
// and leaves; a stream of another episode is then admitted, and the first episode is
// still at step 0. (Before, the closed stream slept, stepped, wrote into the closed
// socket without error, stepped again and only then failed: admitted after about 10 s,
// at step 2.) The wait for the place is bounded, not timed.
TEST(EpisodeStreams, AClosedStreamStopsSteppingAndFreesItsPlace) {
  GatedBackend backend;
  backend.open_gate();
  ServerOptions options;
  options.episode_streams = 1;
  HttpServer server(backend, options);
  const int port = server.start_background("127.0.0.1", 0);
  std::string created;
  const std::string watched = start_episode(port, &created);
  ASSERT_FALSE(watched.empty()) << created;
  const std::string other = start_episode(port, &created);
  ASSERT_FALSE(other.empty()) << created;
  {
    Conn stream(port, get("/api/episodes/" + watched + "/stream?interval_ms=5000"));
    const std::string first = stream.read_until("\"step\":0");
    ASSERT_EQ(first.rfind("HTTP/1.1 200", 0), 0u) << first;
    ASSERT_NE(first.find("event: frame"), std::string::npos) << first;
  }  // closed
  std::string admitted;
  for (int attempt = 0; attempt < 600; ++attempt) {
    Conn again(port, get("/api/episodes/" + other + "/stream?interval_ms=5000"));
    admitted = again.read_until("\r\n\r\n");
    if (admitted.rfind("HTTP/1.1 200", 0) == 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(admitted.rfind("HTTP/1.1 200", 0), 0u) << admitted;
  Conn look(port, get("/api/episodes/" + watched));
  const std::string now = look.read_until("}}");
  EXPECT_EQ(now.rfind("HTTP/1.1 200", 0), 0u) << now;
  EXPECT_NE(now.find("\"step\":0"), std::string::npos)
      << "stepped after its stream closed: " << now;
  server.stop();
}

}  // namespace
}  // namespace gwrl::server::testing
