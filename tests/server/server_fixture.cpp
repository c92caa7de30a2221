// The shared live server of the API tests.
#include "server/server_fixture.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <random>
#include <thread>

namespace gwrl::server::testing {

LiveServer::LiveServer(const std::string& web_root, ServerOptions server_options) {
  data_dir =
      std::filesystem::temp_directory_path() / ("gwrl-api-test-" + std::to_string(::getpid()) +
                                                "-" + std::to_string(std::random_device{}()));
  std::filesystem::create_directories(data_dir);
  BackendOptions options;
  options.data_dir = data_dir.string();
  options.jobs = 2;
  backend = make_pipeline_backend(options);
  server_options.web_root = web_root;
  server_options.heartbeat_ms = 500;
  http = std::make_unique<HttpServer>(*backend, server_options);
  port = http->start_background("127.0.0.1", 0);
}

LiveServer::~LiveServer() {
  http.reset();
  backend.reset();
  std::error_code ec;
  std::filesystem::remove_all(data_dir, ec);
}

httplib::Client LiveServer::client() const {
  httplib::Client c("127.0.0.1", port);
  c.set_read_timeout(30, 0);
  return c;
}

LiveServer& shared_server() {
  static LiveServer server;
  return server;
}

json parse(const httplib::Result& r) {
  if (!r) throw std::runtime_error("no HTTP response: " + httplib::to_string(r.error()));
  return json::parse(r->body);
}

void expect_json_error(const httplib::Result& r, int status, const std::string& field) {
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  EXPECT_EQ(r->status, status) << r->body;
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/json");
  const json body = json::parse(r->body);
  ASSERT_TRUE(body.contains("error")) << r->body;
  EXPECT_FALSE(body["error"].get<std::string>().empty());
  if (!field.empty()) {
    EXPECT_EQ(body.value("field", ""), field) << r->body;
  }
}

json tiny_experiment_request(const std::string& name) {
  // The `smoke` preset cut down further: one environment and regime, GW only, two seeds,
  // and two failing-sensor settings on their default grids.
  return {{"name", name},
          {"preset", "smoke"},
          {"config",
           {{"environments", {"simple-shapes"}},
            {"regimes", {"full"}},
            {"representations", {"attr", "v", "gw"}},
            {"train_modalities", {"attr", "v"}},
            {"algorithms", {"ppo"}},
            {"seeds", 2},
            {"eval_episodes", 3},
            {"robustness", {{"settings", {"switch", "flicker"}}}}}}};
}

std::string run_tiny_experiment(httplib::Client& client, double timeout_s) {
  auto created =
      client.Post("/api/experiments", tiny_experiment_request().dump(), "application/json");
  if (!created || created->status != 201)
    throw std::runtime_error("cannot create the tiny experiment: " +
                             (created ? created->body : "no response"));
  const std::string id = json::parse(created->body)["id"];
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    const json e = parse(client.Get("/api/experiments/" + id));
    const std::string status = e["status"];
    if (status == "done") return id;
    if (status == "failed" || status == "cancelled")
      throw std::runtime_error("the tiny experiment ended " + status + ": " + e.dump());
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  throw std::runtime_error("the tiny experiment did not finish in time");
}

}  // namespace gwrl::server::testing
