// `gwrl serve`: the dashboard and its JSON API on one port, with the pipeline's job
// runner executing the experiments launched from it.
#include <atomic>
#include <csignal>
#include <cstdlib>
#include <cstdio>
#include <pthread.h>
#include <thread>

#include "cli/command.h"
#include "server/http_server.h"
#include "server/pipeline_backend.h"
#include "util/args.h"

namespace gwrl::cli {
namespace {

int serve(const std::vector<std::string>& args) {
  ArgParser p("gwrl serve", "Serve the dashboard and its API; runs launched experiments.");
  p.option("host", "127.0.0.1", "address to listen on")
      .option("port", "8080", "port to listen on (0: any free port)")
      .option("data", "gwrl-data", "directory of the run store and the experiments' files")
      .option("web-root", "", "serve the pages from this directory instead of the built-in copy")
      .option("jobs", "1", "stages run at the same time")
      .flag("log", "print one line per request");
  if (!p.parse(args)) return 0;
  const int64_t port = p.get_int("port");
  if (port < 0 || port > 65535) throw UsageError("--port must be in 0..65535");
  const int64_t jobs = p.get_int("jobs");
  if (jobs < 1 || jobs > 64) throw UsageError("--jobs must be in 1..64");

  // Block SIGINT/SIGTERM in every thread; one thread waits for them and stops the server.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  server::BackendOptions backend_options;
  backend_options.data_dir = p.get("data");
  backend_options.jobs = int(jobs);
  auto backend = server::make_pipeline_backend(backend_options);
  server::ServerOptions options;
  options.web_root = p.get("web-root");
  options.log_requests = p.get_flag("log");
  server::HttpServer http(*backend, options);
  const int bound = http.bind(p.get("host"), int(port));
  std::printf("gwrl: serving http://%s:%d/ (data in %s)\n", p.get("host").c_str(), bound,
              backend_options.data_dir.c_str());
  std::fflush(stdout);

  // The first signal stops serving and waits for running stages to reach a checkpoint;
  // a second one quits at once (they resume on the next start).
  static std::atomic<server::HttpServer*> serving{nullptr};
  serving = &http;
  std::thread([signals] {
    int sig = 0;
    sigwait(&signals, &sig);
    std::fprintf(stderr, "gwrl: stopping (signal %d); waiting for running stages, again to quit now\n", sig);
    if (auto* h = serving.load()) h->stop();
    sigwait(&signals, &sig);
    std::fprintf(stderr, "gwrl: quitting now\n");
    std::_Exit(130);
  }).detach();
  http.run();
  http.stop();  // waits for a stop() the signal thread began
  serving = nullptr;
  return 0;
}

const CommandRegistrar reg({"serve", "serve the dashboard (http://localhost:8080) and run experiments", serve});

}  // namespace
}  // namespace gwrl::cli
