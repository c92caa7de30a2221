// API test of the event stream (/api/events): creating an experiment on the real backend
// shows up as an "experiment" event naming it.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "server/server_fixture.h"

namespace gwrl::server::testing {
namespace {

TEST(EventsApi, StreamsExperimentEvents) {
  auto& server = shared_server();
  std::atomic<bool> stop{false};
  std::string received;
  std::mutex m;
  std::thread listener([&] {
    auto c = server.client();
    c.Get("/api/events", [&](const char* data, size_t n) {
      std::lock_guard lock(m);
      received.append(data, n);
      return !stop.load();
    });
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  auto c = server.client();
  auto r = c.Post("/api/experiments", tiny_experiment_request("events").dump(), "application/json");
  ASSERT_EQ(r->status, 201) << r->body;
  const std::string id = json::parse(r->body)["id"];
  bool seen = false;
  for (int i = 0; i < 100 && !seen; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::lock_guard lock(m);
    seen = received.find("event: experiment\n") != std::string::npos &&
           received.find("\"" + id + "\"") != std::string::npos;
  }
  EXPECT_TRUE(seen) << received.substr(0, 2000);
  stop = true;
  c.Post("/api/experiments/" + id + "/cancel", "", "application/json");
  listener.join();  // the stream's next write (event or heartbeat) sees the stop
  // Clean up so other tests' counts stay meaningful.
  for (int i = 0; i < 300; ++i) {
    const std::string status = parse(c.Get("/api/experiments/" + id))["status"];
    if (status != "queued" && status != "running") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  c.Delete("/api/experiments/" + id, "", "application/json");
}

}  // namespace
}  // namespace gwrl::server::testing
