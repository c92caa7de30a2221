// The table behind `gwrl bench nn`: named benchmark cases, each adding keys to one JSON
// object, plus the timing and peak-memory helpers they share. Other src/cli files add a
// case with a static BenchCaseRegistrar (e.g. the GW training step of src/models).
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace gwrl::cli {

struct BenchSettings {
  int threads = 0;  // resolved thread count (nn::num_threads())
  int64_t batch = 128;
  double min_seconds = 5.0;  // keep timing a case until this much time has passed...
  int min_steps = 2;         // ...and at least this many timed repetitions
  int max_steps = 20;        // ...but never more than this many
};

struct BenchCase {
  std::string name;     // selectable with --only
  std::string summary;  // one line for --list
  int order = 100;      // cases run in increasing order
  // Adds this case's keys (e.g. "vae_ss_w64_train_samples_per_s") to `out`.
  std::function<void(const BenchSettings&, nlohmann::json& out)> run;
};

void register_bench_case(BenchCase bench_case);
// Every registered case, sorted by order then name.
std::vector<BenchCase> bench_cases();

struct BenchCaseRegistrar {
  explicit BenchCaseRegistrar(BenchCase bench_case) { register_bench_case(std::move(bench_case)); }
};

struct Timing {
  double best_s = 0.0;  // fastest repetition
  double median_s = 0.0;
  int repetitions = 0;
};
// Runs `step` once untimed (warm-up), then times it per BenchSettings.
Timing time_repeated(const BenchSettings& settings, const std::function<void()>& step);

// Peak resident set size of this process in MiB (VmHWM of /proc/self/status).
double peak_rss_mib();
// Resets the peak to the current RSS (Linux clear_refs); false if the kernel refuses.
bool reset_peak_rss();

}  // namespace gwrl::cli
