// The run store: every experiment, stage, metric point, artifact and result row, in one
// SQLite database (WAL mode) in the data directory. Thread-safe (one connection behind a
// mutex); each method is one transaction, so a crash never leaves a half-written change.
// Metric points are buffered and written in batches about once a second.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "store/records.h"
#include "store/sqlite.h"
#include "util/metrics.h"

namespace gwrl::store {

double now_seconds();  // Unix time

class RunStore {
 public:
  // Opens or creates `db_path` and migrates it to the latest schema.
  explicit RunStore(const std::string& db_path);
  ~RunStore();  // flushes buffered metrics
  RunStore(const RunStore&) = delete;
  RunStore& operator=(const RunStore&) = delete;

  int schema_version();

  // --- experiments
  // Inserts the experiment and all its stages (status pending) at once; returns its id.
  int64_t create_experiment(const ExperimentRecord& e, const std::vector<StageRecord>& stages);
  std::optional<ExperimentRecord> experiment(int64_t id);
  std::vector<ExperimentRecord> experiments();  // newest first
  // The newest experiment with this config hash that is not done (for resuming).
  std::optional<ExperimentRecord> find_unfinished(const std::string& config_hash);
  void set_experiment_status(int64_t id, const std::string& status, const std::string& error = "");
  // Records that process `pid` runs the experiment (0 releases it) and refreshes the heartbeat.
  void set_experiment_owner(int64_t id, int64_t pid);
  // The executor block it last ran with (JSON, experiment/executor_options.h).
  void set_experiment_executor(int64_t id, const std::string& executor);
  void heartbeat(int64_t id);
  void delete_experiment(int64_t id);  // with its stages, metrics, artifacts, results

  // --- stages
  std::vector<StageRecord> stages(int64_t experiment_id);
  std::optional<StageRecord> stage(int64_t stage_id);
  // The newest stage that computed the output of config hash `hash` itself (done, not
  // reused from the cache), in any experiment: where a reused stage's metrics are.
  std::optional<int64_t> stage_that_computed(const std::string& hash);
  // Marks a stage running, counts the attempt and opens a stage_runs row (returned).
  int64_t start_stage(int64_t stage_id, int64_t pid);
  // Ends a run: done (with its artifacts, result rows and cache entry, atomically),
  // failed or cancelled. `run_id` 0 when no execution happened (a cache hit).
  struct Completion {
    std::string status;  // done, failed, cancelled, blocked
    std::string error;
    bool cached = false;
    std::string dir;
    std::vector<ArtifactRecord> artifacts;
    std::vector<ResultRow> results;
    std::optional<CacheEntry> cache_entry;
  };
  void finish_stage(int64_t stage_id, int64_t run_id, const Completion& c);
  void set_stage_progress(int64_t stage_id, double progress);
  // Where the stage runs when not in this process, e.g. "slurm 123 RUNNING" (records.h).
  void set_stage_job(int64_t stage_id, const std::string& job);
  // A done stage whose output turned out damaged goes back to pending to be computed
  // again: progress and times cleared (its next run is timed afresh), `reason` as its error.
  void reopen_stage(int64_t stage_id, const std::string& reason);
  // Crash recovery: stages left running or cancelled go back to pending, blocked ones
  // too (their inputs get another chance), open stage_runs are closed as "interrupted".
  // Returns how many stages were reset.
  int reset_unfinished_stages(int64_t experiment_id, bool include_failed);
  std::vector<StageRun> stage_runs(int64_t stage_id);

  // --- cache of finished stage outputs, by config hash
  std::optional<CacheEntry> cache_lookup(const std::string& hash);
  void cache_remove(const std::string& hash);
  std::vector<CacheEntry> cache_entries();

  // --- metrics (non-finite values are not stored: a gap in the curve, as in TensorBoard's
  // plots; SB3's explained_variance is NaN whenever a rollout's returns are all equal)
  void record_metric(int64_t stage_id, int64_t step, std::string_view name, double value);
  MetricsSink metrics_sink(int64_t stage_id);
  void flush_metrics();
  // Points of a stage with id > since, oldest first, at most `limit`.
  std::vector<MetricPoint> metrics(int64_t stage_id, int64_t since = 0, int64_t limit = 100000);
  std::vector<std::string> metric_names(int64_t stage_id);
  // Every (name, step) of a stage's points, buffered ones included.
  std::set<std::pair<std::string, int64_t>> metric_keys(int64_t stage_id);

  // --- artifacts and results
  std::vector<ArtifactRecord> artifacts(int64_t stage_id);
  std::vector<ArtifactRecord> experiment_artifacts(int64_t experiment_id);
  std::optional<ArtifactRecord> artifact(int64_t artifact_id);
  std::vector<ResultRow> results(int64_t experiment_id);

  // --- change notification: bumped by every write, for live views (SSE).
  uint64_t version() const { return version_.load(); }
  // Blocks until version() > since or the timeout passes; returns version().
  uint64_t wait_for_change(uint64_t since, int timeout_ms);

 private:
  Statement& stmt(const std::string& sql);  // cached prepared statement; hold mu_
  void bump();
  void flush_locked();
  void flusher_loop();

  std::mutex mu_;
  std::unique_ptr<Database> db_;
  std::map<std::string, std::unique_ptr<Statement>> cache_;
  std::vector<MetricPoint> pending_metrics_;
  std::atomic<uint64_t> version_{1};
  std::mutex change_mu_;
  std::condition_variable change_cv_;
  std::condition_variable flusher_cv_;
  bool stopping_ = false;
  std::thread flusher_;
};

}  // namespace gwrl::store
