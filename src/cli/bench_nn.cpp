// `gwrl bench nn`: throughput of the nn library on this machine, as one JSON object, and
// the case registry. Here: a 1024x1024 float GEMM (the roof); the models' training steps
// are in bench_models.cpp, encoder inference in bench_encode.cpp.
#include "cli/bench_nn.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>

#include "cli/command.h"
#include "nn/autodiff.h"
#include "nn/ops.h"
#include "nn/optim.h"
#include "nn/tensor.h"
#include "nn/threads.h"
#include "util/args.h"
#include "util/rng.h"

namespace gwrl::cli {

// ---- registry and shared helpers -------------------------------------------------------
namespace {
std::vector<BenchCase>& registry() {
  static std::vector<BenchCase> r;
  return r;
}
}  // namespace

void register_bench_case(BenchCase bench_case) { registry().push_back(std::move(bench_case)); }

std::vector<BenchCase> bench_cases() {
  auto cases = registry();
  std::sort(cases.begin(), cases.end(), [](const BenchCase& a, const BenchCase& b) {
    return a.order != b.order ? a.order < b.order : a.name < b.name;
  });
  return cases;
}

Timing time_repeated(const BenchSettings& settings, const std::function<void()>& step) {
  using clock = std::chrono::steady_clock;
  step();  // warm-up: first-touch allocations, lazily built state
  std::vector<double> times;
  const auto start = clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(clock::now() - start).count(); };
  while (
      static_cast<int>(times.size()) < settings.max_steps &&
      (static_cast<int>(times.size()) < settings.min_steps || elapsed() < settings.min_seconds)) {
    const auto t0 = clock::now();
    step();
    times.push_back(std::chrono::duration<double>(clock::now() - t0).count());
  }
  std::sort(times.begin(), times.end());
  return {times.front(), times[times.size() / 2], static_cast<int>(times.size())};
}

double peak_rss_mib() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;  // kB
  return -1.0;
}

bool reset_peak_rss() {
  std::ofstream clear("/proc/self/clear_refs");
  clear << "5";  // "5" resets VmHWM to the current RSS (Linux >= 4.0)
  clear.flush();
  return static_cast<bool>(clear);
}

namespace {

using nn::Shape;
using nn::Tensor;
using nn::Var;

// ---- GEMM: the roof (nn::matmul, i.e. Eigen's GEMM plus one output allocation) ---------
void bench_gemm(const BenchSettings& settings, nlohmann::json& out) {
  const int64_t n = 1024;
  Rng rng(1);
  const Var a(Tensor::randn({n, n}, rng)), b(Tensor::randn({n, n}, rng));
  BenchSettings s = settings;
  s.min_steps = 10;
  s.min_seconds = 1.0;
  s.max_steps = 50;
  nn::NoGradGuard no_grad;
  float sink = 0.0f;
  const Timing t = time_repeated(s, [&] { sink += nn::matmul(a, b).value()[0]; });
  if (!std::isfinite(sink)) throw std::runtime_error("bench gemm: non-finite product");
  out["gemm_gflops"] = 2.0 * double(n) * n * n / t.best_s / 1e9;
}

const BenchCaseRegistrar gemm_case({"gemm", "1024x1024 float GEMM (Eigen), all threads", 0,
                                    bench_gemm});
int run_bench_nn(const std::vector<std::string>& args) {
  ArgParser parser("gwrl bench nn", "Throughput of the nn library (GEMM, VAE training steps)");
  parser.flag("json", "print one JSON object (default: one key per line)")
      .option("only", "", "comma-separated case names to run (default: all; see --list)")
      .flag("list", "list the cases and exit")
      .option("threads", "0", "threads for Eigen and the nn kernels (0 = every core)")
      .option("batch", "128", "batch size of the training-step cases")
      .option("min-seconds", "5", "time each case for at least this long")
      .option("max-steps", "20", "at most this many timed repetitions per case");
  if (!parser.parse(args)) return 0;
  const auto cases = bench_cases();
  if (parser.get_flag("list")) {
    for (const auto& c : cases) std::printf("%-16s %s\n", c.name.c_str(), c.summary.c_str());
    return 0;
  }
  const auto only = split_list(parser.get("only"));
  for (const auto& name : only)
    if (std::none_of(cases.begin(), cases.end(),
                     [&](const BenchCase& c) { return c.name == name; }))
      throw UsageError("--only: unknown case '" + name + "' (see gwrl bench nn --list)");
  const int64_t threads = parser.get_int("threads"), batch = parser.get_int("batch");
  if (threads < 0) throw UsageError("--threads must be >= 0");
  if (batch < 2) throw UsageError("--batch must be >= 2 (batch norm needs two samples)");
  nn::set_num_threads(static_cast<int>(threads));
  BenchSettings settings;
  settings.threads = nn::num_threads();
  settings.batch = batch;
  settings.min_seconds = parser.get_double("min-seconds");
  settings.max_steps = static_cast<int>(std::max<int64_t>(1, parser.get_int("max-steps")));
  settings.min_steps = std::min(settings.min_steps, settings.max_steps);

  nlohmann::json out = nlohmann::json::object();
  out["impl"] = "gwrl";
  out["threads"] = settings.threads;
  out["batch"] = settings.batch;
  for (const auto& c : cases) {
    if (!only.empty() && std::find(only.begin(), only.end(), c.name) == only.end()) continue;
    if (!parser.get_flag("json")) std::fprintf(stderr, "running %s...\n", c.name.c_str());
    c.run(settings, out);
  }
  out["peak_rss_mib"] = peak_rss_mib();
  if (parser.get_flag("json")) {
    std::cout << out.dump(1) << "\n";
  } else {
    for (const auto& [key, value] : out.items()) std::cout << key << " " << value << "\n";
  }
  return 0;
}

const CommandRegistrar bench_nn_command({"bench nn", "benchmark the nn library (JSON with --json)",
                                         run_bench_nn});

}  // namespace
}  // namespace gwrl::cli
