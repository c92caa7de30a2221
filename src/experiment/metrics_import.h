// A batch job's metric points into the run store, exactly once. The job appends them to
// <stage>.partial/.job/metrics.jsonl (stage_files.h); its controller imports the new
// complete lines as they come and records how far it got in .job/imported, written only
// after the store committed those points. A controller killed between the commit and that
// write replays a few lines on restart: once_per_point drops every (name, step) the store
// already holds, so a replay adds nothing (one point per metric and step, as a requeued
// job that resumes from a checkpoint and logs its last steps again also needs).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <set>
#include <string>
#include <utility>

#include "util/metrics.h"

namespace gwrl::experiment {

using MetricKeys = std::set<std::pair<std::string, int64_t>>;  // (name, step)

// `sink` without the points whose (name, step) is in `stored` (what the store held when the
// controller took the stage over).
MetricsSink once_per_point(MetricKeys stored, MetricsSink sink);

class MetricsImporter {
 public:
  // job_dir: <stage>.partial/.job; flush makes what `sink` got durable (the store commits).
  MetricsImporter(std::filesystem::path job_dir, MetricsSink sink, std::function<void()> flush);
  void import();  // the complete lines added since the last call (a damaged line is skipped)

 private:
  std::filesystem::path dir_;
  MetricsSink sink_;
  std::function<void()> flush_;
  int64_t offset_ = 0;  // bytes of metrics.jsonl given to sink_
  int64_t saved_ = 0;   // the offset in .job/imported
};

}  // namespace gwrl::experiment
