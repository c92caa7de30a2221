// `gwrl serve`: the dashboard and its JSON API on one port, with the pipeline's job
// runner executing the experiments launched from it.
#include <pthread.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include "cli/command.h"
#include "cli/executor_flags.h"
#include "server/access_policy.h"
#include "server/http_server.h"
#include "server/pipeline_backend.h"
#include "util/args.h"

namespace gwrl::cli {
namespace {

struct TokenChoice {
  std::string value;   // empty: no token
  std::string source;  // "--token", "GWRL_TOKEN" or "generated"
};

// A token is needed beyond loopback (anyone on the network could launch experiments
// otherwise) and on request; --token wins over GWRL_TOKEN, else one is generated.
TokenChoice choose_token(const std::string& flag, bool require, const std::string& host) {
  const char* env = std::getenv("GWRL_TOKEN");
  if (!flag.empty()) return {flag, "--token"};
  if (env && *env) return {env, "GWRL_TOKEN"};
  if (require || !server::is_loopback_host(host)) return {server::generate_token(), "generated"};
  return {};
}

void print_address(const std::string& host, int port, const TokenChoice& token,
                   const std::string& data_dir) {
  const bool wildcard = host == "0.0.0.0" || host == "::" || host.empty();
  const std::string shown = wildcard                              ? "127.0.0.1"
                            : host.find(':') != std::string::npos ? "[" + host + "]"
                                                                  : host;
  const std::string base = "http://" + shown + ":" + std::to_string(port) + "/";
  std::printf("gwrl: serving %s on %s:%d (data in %s)\n", base.c_str(), host.c_str(), port,
              data_dir.c_str());
  if (token.source == "generated")
    std::printf("gwrl: open %s?token=%s\n", base.c_str(), token.value.c_str());
  else if (!token.value.empty())
    std::printf("gwrl: requests need the token from %s (open %s?token=...)\n", token.source.c_str(),
                base.c_str());
  std::fflush(stdout);
}

int serve(const std::vector<std::string>& args) {
  ArgParser p("gwrl serve", "Serve the dashboard and its API; runs launched experiments.");
  p.option("host", "127.0.0.1", "address to listen on")
      .option("port", "8080", "port to listen on (0: any free port)")
      .option("data", "gwrl-data", "directory of the run store and the experiments' files")
      .option("web-root", "", "serve the pages from this directory instead of the built-in copy")
      .option("jobs", "0", "stages run at the same time (0: one per core, as gwrl run does)")
      .option("token", "",
              "token every request needs (default: $GWRL_TOKEN; generated when listening "
              "beyond loopback)")
      .flag("require-token", "need a token on loopback too (generated unless given)")
      .option("allowed-hosts", "",
              "comma-separated Host names to serve besides localhost and IP addresses "
              "('*': any)")
      .flag("log", "print one line per request");
  add_executor_flags(p);
  if (!p.parse(args)) return 0;
  const int64_t port = p.get_int("port");
  if (port < 0 || port > 65535) throw UsageError("--port must be in 0..65535");
  const int64_t jobs = p.get_int("jobs");
  if (jobs < 0 || jobs > 1024) throw UsageError("--jobs must be in 0..1024 (0: one per core)");

  // Block SIGINT/SIGTERM in every thread; one thread waits for them and stops the server.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  server::BackendOptions backend_options;
  backend_options.data_dir = p.get("data");
  backend_options.jobs = int(jobs);
  // --executor slurm: the default of experiments launched without an executor block of
  // their own (the launch form offers the choice when sbatch is found); --jobs then also
  // bounds the jobs in flight (256 unless given).
  backend_options.executor = executor_block(p, nlohmann::json(), nlohmann::json::object());
  const bool slurm =
      experiment::read_executor(backend_options.executor, "executor").kind == "slurm";
  if (slurm && p.given("jobs")) backend_options.jobs_in_flight = int(jobs);
  auto backend = server::make_pipeline_backend(backend_options);
  server::ServerOptions options;
  options.web_root = p.get("web-root");
  options.log_requests = p.get_flag("log");
  options.allowed_hosts = split_list(p.get("allowed-hosts"));
  const std::string host = p.get("host");
  const TokenChoice token = choose_token(p.get("token"), p.get_flag("require-token"), host);
  options.token = token.value;
  server::HttpServer http(*backend, options);
  const int bound = http.bind(host, int(port));
  print_address(host, bound, token, backend_options.data_dir);

  // The first signal stops serving and waits for running stages to reach a checkpoint;
  // a second one quits at once (they resume on the next start).
  static std::atomic<server::HttpServer*> serving{nullptr};
  serving = &http;
  std::thread([signals] {
    int sig = 0;
    sigwait(&signals, &sig);
    std::fprintf(
        stderr, "gwrl: stopping (signal %d); waiting for running stages, again to quit now\n", sig);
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

const CommandRegistrar reg({"serve",
                            "serve the dashboard (http://localhost:8080) and run experiments",
                            serve});

}  // namespace
}  // namespace gwrl::cli
