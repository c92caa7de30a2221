// ExperimentService: the library API over the pipeline that the CLI (`gwrl run`,
// `gwrl results`, `gwrl figures`) and the dashboard server use. It owns the run store
// (<data_dir>/gwrl.db) and the job runner; every method is thread-safe.
//
// Data directory layout:
//   <data_dir>/gwrl.db                      SQLite run store (WAL: also -wal, -shm)
//   <data_dir>/cache/<kind>-<hash>/         the finished output of a stage, shared by every
//                                           experiment whose stage has that config hash
//   <data_dir>/cache/<kind>-<hash>.partial/ a stage in progress (its checkpoints)
// Every finished stage directory holds manifest.json (files with size and sha256) and
// results.json (result rows, empty except for eval stages), plus what its kind writes
// (see executors.h). The store's artifact rows list those files with paths relative to
// the data directory; artifact_file() resolves one to an absolute path.
//
// Live updates: version() increases with every change in the store (stage status and
// progress, metric batches about once a second, results); wait_for_change() blocks
// until it does, for server-sent events.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "experiment/config.h"
#include "experiment/runner.h"
#include "experiment/stage_context.h"
#include "store/records.h"
#include "store/run_store.h"

namespace gwrl::experiment {

struct ServiceOptions {
  std::string data_dir = "gwrl-data";
  int concurrency = 0;              // stages run here at once (0 = the number of cores)
  int cores = 0;                    // threads shared by running stages (0 = the number of cores)
  int jobs_in_flight = 256;         // stages launched elsewhere (Slurm jobs) at once
  bool resume_interrupted = false;  // on construction, resume experiments a dead process left
  std::optional<ExecutorMap> executors;  // default: default_executors()
  // Where an experiment's stages run. Each experiment keeps the executor block it was
  // created with (its config's "executor", else this default; executor_options.h) in the
  // run store, and runs there whenever it is started, here or after a restart: this
  // block's launcher (built at construction: a missing sbatch fails here), or, when the
  // block is empty, `launcher` (null: stages run in this process).
  nlohmann::json executor = nlohmann::json::object();
  std::shared_ptr<StageLauncher> launcher;
};

// An executor block this process cannot use (a Slurm block without sbatch in PATH).
struct ExecutorUnavailable : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Counts of an experiment's stages by status, and overall progress in [0, 1].
struct ExperimentSummary {
  store::ExperimentRecord experiment;
  int total = 0, pending = 0, running = 0, done = 0, failed = 0, blocked = 0, cancelled = 0,
      cached = 0;
  double progress = 0;
};

class ExperimentService {
 public:
  explicit ExperimentService(ServiceOptions options = {});
  ~ExperimentService();  // interrupts running stages; they resume on the next start

  // Validates (throws ConfigError naming the field), expands into stages, stores the
  // experiment with its executor block and, if `start`, schedules it. Returns its id.
  // Throws ExecutorUnavailable (nothing stored) if its executor cannot be used here (a
  // Slurm block without sbatch in PATH).
  int64_t create(const nlohmann::json& config, bool start = true);
  // Like create, but if an unfinished experiment with the same canonical config exists,
  // resumes that one instead (`resumed` tells which happened), with the config's
  // executor block if it has one.
  int64_t create_or_resume(const nlohmann::json& config, bool* resumed = nullptr);

  // (Re)starts an unfinished experiment where its stored executor block says (its
  // finished stages stay); set_executor() first to move it.
  void start(int64_t id);
  // Stores the executor block experiment `id` runs with from its next start (validated:
  // throws ConfigError naming `path`, or ExecutorUnavailable if this process cannot use
  // it; then nothing is stored).
  void set_executor(int64_t id, const nlohmann::json& block, const std::string& path);
  // How many of the experiment's stages advance at once, for the time left
  // (Runner::parallel_stages): 0 when they run as Slurm jobs. parallel_stages_of: the
  // same for an experiment that would be created with this executor block ({}: the
  // default).
  int parallel_stages(int64_t id);
  int parallel_stages_of(const nlohmann::json& executor_block);
  void cancel(int64_t id);  // interrupts it; start() resumes later
  // Deletes the experiment and its rows; refuses a running one (std::runtime_error).
  // Shared cache directories stay (other experiments may use them; collect_garbage in
  // cache_gc.h removes those no experiment refers to).
  void remove(int64_t id);
  // Running here, or in another live process that owns it (its heartbeat is fresh).
  bool is_running_anywhere(const store::ExperimentRecord& e);
  void wait(int64_t id);
  bool wait_for(int64_t id, int timeout_ms);

  std::vector<store::ExperimentRecord> list();
  std::optional<store::ExperimentRecord> get(int64_t id);
  ExperimentSummary summary(int64_t id);  // std::out_of_range if unknown
  std::vector<store::StageRecord> stages(int64_t id);
  std::optional<store::StageRecord> stage(int64_t stage_id);
  std::vector<store::MetricPoint> metrics(int64_t stage_id, int64_t since = 0,
                                          int64_t limit = 100000);
  std::vector<std::string> metric_names(int64_t stage_id);
  std::vector<store::ArtifactRecord> artifacts(int64_t stage_id);
  std::vector<store::ArtifactRecord> experiment_artifacts(int64_t id);
  std::optional<store::ArtifactRecord> artifact(int64_t artifact_id);
  std::string artifact_file(const store::ArtifactRecord& a) const;  // absolute path
  std::vector<store::ResultRow> results(int64_t id);

  uint64_t version() const { return store_->version(); }
  uint64_t wait_for_change(uint64_t since, int timeout_ms) {
    return store_->wait_for_change(since, timeout_ms);
  }

  const std::string& data_dir() const { return options_.data_dir; }
  store::RunStore& store() { return *store_; }
  Runner& runner() { return *runner_; }

 private:
  int64_t insert(const ExperimentConfig& config, const nlohmann::json& executor, bool start);
  // The block an experiment runs with: its stored one, else the default.
  nlohmann::json executor_of(const store::ExperimentRecord& e) const;
  // The launcher of a block (null: here), one per distinct block, so that experiments on
  // the same cluster settings share one squeue poller; throws ExecutorUnavailable if
  // Slurm's tools are missing.
  std::shared_ptr<StageLauncher> launcher_of(const nlohmann::json& block);
  bool launched(const nlohmann::json& block) const;

  ServiceOptions options_;
  std::mutex launchers_mu_;
  std::map<std::string, std::shared_ptr<StageLauncher>> launchers_;  // block's JSON -> launcher
  std::unique_ptr<store::RunStore> store_;
  std::unique_ptr<Runner> runner_;
};

}  // namespace gwrl::experiment
