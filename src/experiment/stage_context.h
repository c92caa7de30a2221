// What a stage executor gets to do its work: its settings, the output directories of its
// finished inputs, its own output directory, and hooks for progress, metrics and
// cancellation. Executors are small adapters to the envs/models/rl libraries.
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "store/records.h"
#include "util/metrics.h"

namespace gwrl::experiment {

// Thrown by an executor (or by StageContext::check_cancelled) when asked to stop; the
// stage keeps its partial directory, so a resumed run continues from its checkpoint.
struct StageCancelled : std::runtime_error {
  StageCancelled() : std::runtime_error("cancelled") {}
};

struct StageContext {
  std::string key, kind, hash;
  nlohmann::json config;                                // the stage's settings (stages.cpp)
  std::map<std::string, std::string> inputs;            // role -> absolute output dir of that input
  std::map<std::string, nlohmann::json> input_configs;  // role -> that input's settings
  std::string out_dir;  // absolute; persists across crashes until the stage is done
  int threads = 1;      // cores this stage may use (at its start)
  // Set by the job runner: the cores the stage may use now, which change as other stages
  // start and end (the kernels give the same bits whatever the count). Executors follow it
  // through use_stage_threads (executors_impl.h).
  const std::atomic<int>* threads_now = nullptr;
  MetricsSink metrics = [](int64_t, std::string_view, double) {};
  std::function<void()> flush_metrics = [] {};  // makes the points given to `metrics` durable
  std::function<void(double)> progress = [](double) {};  // 0..1, cheap to call often
  std::function<bool()> cancelled = [] { return false; };
  std::vector<store::ResultRow> results;  // eval stages append their rows here

  void check_cancelled() const {
    if (cancelled()) throw StageCancelled();
  }
  const std::string& input(const std::string& role) const;  // throws naming the role
};

using Executor = std::function<void(StageContext&)>;
using ExecutorMap = std::map<std::string, Executor>;  // stage kind -> executor

}  // namespace gwrl::experiment
