// Metric import from a batch job's metrics.jsonl (see metrics_import.h).
#include "experiment/metrics_import.h"

#include <fstream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>

#include "experiment/stage_files.h"

namespace gwrl::experiment {
namespace fs = std::filesystem;
using nlohmann::json;

MetricsSink once_per_point(MetricKeys stored, MetricsSink sink) {
  auto seen = std::make_shared<MetricKeys>(std::move(stored));
  auto mu = std::make_shared<std::mutex>();
  return [seen, mu, sink = std::move(sink)](int64_t step, std::string_view name, double v) {
    {
      std::lock_guard lk(*mu);
      if (seen->count({std::string(name), step})) return;
    }
    sink(step, name, v);
  };
}

MetricsImporter::MetricsImporter(fs::path job_dir, MetricsSink sink, std::function<void()> flush)
    : dir_(std::move(job_dir)), sink_(std::move(sink)), flush_(std::move(flush)) {
  std::ifstream in(dir_ / "imported");
  in >> offset_;
  if (!in || offset_ < 0) offset_ = 0;
  saved_ = offset_;
}

void MetricsImporter::import() {
  std::ifstream in(dir_ / "metrics.jsonl", std::ios::binary);
  if (in) {
    in.seekg(std::streamoff(offset_));
    std::string line;
    while (std::getline(in, line)) {
      if (in.eof()) break;  // a line still being written
      offset_ += int64_t(line.size()) + 1;
      try {
        const json m = json::parse(line);
        sink_(m.at("step").get<int64_t>(), m.at("name").get<std::string>(),
              m.at("value").get<double>());
      } catch (const json::exception&) {
        // a damaged line costs one point, never the stage
      }
    }
  }
  if (offset_ == saved_) return;
  try {
    if (flush_) flush_();  // first the points into the store, then the offset that says so
    write_text_atomic(dir_ / "imported", std::to_string(offset_) + "\n");
    saved_ = offset_;
  } catch (const std::exception&) {
    // A busy store or a full disk: the points wait in the store's buffer and the offset
    // file stays behind them; the next call retries, a replay adds nothing.
  }
}

}  // namespace gwrl::experiment
