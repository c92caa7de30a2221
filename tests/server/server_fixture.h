// A gwrl server on a free 127.0.0.1 port, with the real backend (run store + pipeline)
// on a temporary data directory, shared by the API tests of one binary; plus an
// httplib::Client and the tiny experiment the tests run.
#pragma once

#include <httplib.h>

#include <filesystem>
#include <memory>
#include <string>

#include "server/http_server.h"
#include "server/pipeline_backend.h"

namespace gwrl::server::testing {

struct LiveServer {
  std::filesystem::path data_dir;
  std::unique_ptr<ApiBackend> backend;
  std::unique_ptr<HttpServer> http;
  int port = 0;

  explicit LiveServer(const std::string& web_root = "", ServerOptions options = {});
  ~LiveServer();
  httplib::Client client() const;
};

// The shared server (started on first use, stopped at exit).
LiveServer& shared_server();

// The body of POST /api/experiments for an experiment small enough to finish in seconds.
json tiny_experiment_request(const std::string& name = "api test");

// Creates the tiny experiment and waits (up to `timeout_s`) until it is done; returns its id.
std::string run_tiny_experiment(httplib::Client& client, double timeout_s = 120);

json parse(const httplib::Result& r);

// Expects a JSON error response: the status, a non-empty "error" message and, when given,
// the "field" it names.
void expect_json_error(const httplib::Result& r, int status, const std::string& field = "");

}  // namespace gwrl::server::testing
