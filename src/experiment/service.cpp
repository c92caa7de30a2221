// ExperimentService (see service.h).
#include "experiment/service.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "experiment/executor_options.h"
#include "experiment/executors.h"
#include "experiment/results.h"
#include "experiment/stage_record.h"
#include "experiment/stages.h"
#include "store/sha256.h"

namespace gwrl::experiment {
namespace fs = std::filesystem;
using nlohmann::json;

ExperimentService::ExperimentService(ServiceOptions options) : options_(std::move(options)) {
  fs::create_directories(options_.data_dir);
  store_ = std::make_unique<store::RunStore>((fs::path(options_.data_dir) / "gwrl.db").string());
  if (!options_.executor.is_object()) options_.executor = json::object();
  launcher_of(options_.executor);  // a default that cannot be used fails before anything runs
  RunnerOptions ro;
  ro.data_dir = options_.data_dir;
  ro.concurrency = options_.concurrency;
  ro.cores = options_.cores;
  ro.jobs_in_flight = options_.jobs_in_flight;
  ro.executors = options_.executors ? *options_.executors : default_executors();
  runner_ = std::make_unique<Runner>(*store_, std::move(ro));
  if (options_.resume_interrupted)
    for (const auto& e : store_->experiments())
      if ((e.status == "running" || e.status == "interrupted") &&
          !(e.owner_pid && process_alive(e.owner_pid) && e.owner_pid != getpid())) {
        try {
          start(e.id);  // where it ran: re-attached to its Slurm jobs if it had some
        } catch (const std::exception& ex) {
          // owned by another live process (leave it to that one), or its executor is not
          // usable here (a Slurm block without sbatch): it stays interrupted
          std::fprintf(stderr, "gwrl: experiment %lld not resumed: %s\n", (long long)e.id,
                       ex.what());
        }
      }
}

json ExperimentService::executor_of(const store::ExperimentRecord& e) const {
  if (!e.executor.empty()) {
    try {
      const json block = json::parse(e.executor);
      if (block.is_object() && !block.empty()) return block;
    } catch (const json::exception&) {
      // a damaged block: the default decides
    }
  }
  return options_.executor;
}

bool ExperimentService::launched(const json& block) const {
  return block.empty() ? options_.launcher != nullptr : block.value("kind", "local") == "slurm";
}

std::shared_ptr<StageLauncher> ExperimentService::launcher_of(const json& block) {
  if (block.empty()) return options_.launcher;
  const ExecutorChoice choice = read_executor(block, "config.executor");
  if (choice.kind != "slurm") return nullptr;
  std::lock_guard lk(launchers_mu_);
  auto& l = launchers_[block.dump()];
  if (!l) {
    SlurmOptions o = choice.slurm;
    o.data_dir = options_.data_dir;
    try {
      l = make_slurm_launcher(o);
    } catch (const std::runtime_error& e) {  // sbatch, squeue or scancel is missing
      launchers_.erase(block.dump());
      throw ExecutorUnavailable(e.what());
    }
  }
  return l;
}

int ExperimentService::parallel_stages(int64_t id) {
  const auto e = store_->experiment(id);
  return runner_->parallel_stages(e && launched(executor_of(*e)));
}

int ExperimentService::parallel_stages_of(const json& block) {
  return runner_->parallel_stages(launched(overlay_executor(options_.executor, block)));
}

void ExperimentService::set_executor(int64_t id, const json& block, const std::string& path) {
  read_executor(block, path);
  launcher_of(block);  // usable here, before it is stored
  store_->set_experiment_executor(id, block.dump());
}

ExperimentService::~ExperimentService() {
  runner_->shutdown();
  runner_.reset();
  store_.reset();
}

int64_t ExperimentService::insert(const ExperimentConfig& config, const json& executor,
                                  bool start) {
  // The block it will run with, stored with it; its launcher first, so that an executor
  // this process cannot use stores nothing.
  const json block = overlay_executor(options_.executor, executor);
  auto launcher = launcher_of(block);
  const auto specs = expand_stages(config);
  store::ExperimentRecord e;
  e.name = config.name;
  e.config = config.canonical();
  e.config_hash = store::sha256_hex(e.config);
  std::vector<store::StageRecord> stages;
  for (const auto& s : specs) stages.push_back(pending_stage_record(s));
  const int64_t id = store_->create_experiment(e, stages);
  // Nothing to store when no block was given anywhere: it then runs where the process
  // that starts it says by default, as it always did.
  if (!block.empty()) store_->set_experiment_executor(id, block.dump());
  if (start) runner_->start(id, launcher);
  return id;
}

namespace {
json executor_field(const json& config) {
  return config.is_object() && config.contains("executor") ? config["executor"] : json::object();
}
}  // namespace

int64_t ExperimentService::create(const json& config, bool start) {
  return insert(parse_config(config), executor_field(config), start);
}

int64_t ExperimentService::create_or_resume(const json& config, bool* resumed) {
  const auto c = parse_config(config);
  if (auto e = store_->find_unfinished(store::sha256_hex(c.canonical()))) {
    if (!executor_field(config).empty())
      set_executor(e->id, overlay_executor(executor_of(*e), executor_field(config)),
                   "config.executor");
    start(e->id);
    if (resumed) *resumed = true;
    return e->id;
  }
  if (resumed) *resumed = false;
  return insert(c, executor_field(config), true);
}

void ExperimentService::start(int64_t id) {
  const auto e = store_->experiment(id);
  if (!e) throw std::runtime_error("no experiment " + std::to_string(id));
  runner_->start(id, launcher_of(executor_of(*e)));
}
void ExperimentService::cancel(int64_t id) { runner_->cancel(id); }
void ExperimentService::wait(int64_t id) { runner_->wait(id); }
bool ExperimentService::wait_for(int64_t id, int timeout_ms) {
  return runner_->wait_for(id, timeout_ms);
}

bool ExperimentService::is_running_anywhere(const store::ExperimentRecord& e) {
  return runner_->is_active(e.id) || owned_by_another_live_process(e);
}

void ExperimentService::remove(int64_t id) {
  auto e = store_->experiment(id);
  if (!e) throw std::out_of_range("no experiment " + std::to_string(id));
  if (is_running_anywhere(*e))
    throw std::runtime_error("experiment " + std::to_string(id) + " is running: cancel it first");
  store_->delete_experiment(id);
}

std::vector<store::ExperimentRecord> ExperimentService::list() { return store_->experiments(); }
std::optional<store::ExperimentRecord> ExperimentService::get(int64_t id) {
  return store_->experiment(id);
}

ExperimentSummary ExperimentService::summary(int64_t id) {
  auto e = store_->experiment(id);
  if (!e) throw std::out_of_range("no experiment " + std::to_string(id));
  ExperimentSummary s;
  s.experiment = *e;
  for (const auto& st : store_->stages(id)) {
    s.total++;
    if (st.status == "pending")
      s.pending++;
    else if (st.status == "running")
      s.running++;
    else if (st.status == "done")
      s.done++;
    else if (st.status == "failed")
      s.failed++;
    else if (st.status == "blocked")
      s.blocked++;
    else if (st.status == "cancelled")
      s.cancelled++;
    if (st.cached) s.cached++;
    s.progress += st.status == "done" ? 1.0 : st.status == "running" ? st.progress : 0.0;
  }
  if (s.total) s.progress /= s.total;
  return s;
}

std::vector<store::StageRecord> ExperimentService::stages(int64_t id) { return store_->stages(id); }
std::optional<store::StageRecord> ExperimentService::stage(int64_t stage_id) {
  return store_->stage(stage_id);
}
std::vector<store::MetricPoint> ExperimentService::metrics(int64_t stage_id, int64_t since,
                                                           int64_t limit) {
  return store_->metrics(stage_id, since, limit);
}
std::vector<std::string> ExperimentService::metric_names(int64_t stage_id) {
  return store_->metric_names(stage_id);
}
std::vector<store::ArtifactRecord> ExperimentService::artifacts(int64_t stage_id) {
  return store_->artifacts(stage_id);
}
std::vector<store::ArtifactRecord> ExperimentService::experiment_artifacts(int64_t id) {
  return store_->experiment_artifacts(id);
}
std::optional<store::ArtifactRecord> ExperimentService::artifact(int64_t artifact_id) {
  return store_->artifact(artifact_id);
}
std::string ExperimentService::artifact_file(const store::ArtifactRecord& a) const {
  return fs::absolute(fs::path(options_.data_dir) / a.path).string();
}
std::vector<store::ResultRow> ExperimentService::results(int64_t id) { return store_->results(id); }

}  // namespace gwrl::experiment
