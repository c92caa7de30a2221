// ExperimentService (see service.h).
#include "experiment/service.h"

#include <unistd.h>

#include <filesystem>

#include "experiment/executors.h"
#include "experiment/results.h"
#include "experiment/stages.h"
#include "store/sha256.h"

namespace gwrl::experiment {
namespace fs = std::filesystem;
using nlohmann::json;

ExperimentService::ExperimentService(ServiceOptions options) : options_(std::move(options)) {
  fs::create_directories(options_.data_dir);
  store_ = std::make_unique<store::RunStore>((fs::path(options_.data_dir) / "gwrl.db").string());
  RunnerOptions ro;
  ro.data_dir = options_.data_dir;
  ro.concurrency = options_.concurrency;
  ro.cores = options_.cores;
  ro.executors = options_.executors ? *options_.executors : default_executors();
  ro.launcher = options_.launcher;
  runner_ = std::make_unique<Runner>(*store_, std::move(ro));
  if (options_.resume_interrupted)
    for (const auto& e : store_->experiments())
      if ((e.status == "running" || e.status == "interrupted") &&
          !(e.owner_pid && process_alive(e.owner_pid) && e.owner_pid != getpid())) {
        try {
          runner_->start(e.id);
        } catch (const std::exception&) {
          // owned by another live process: leave it to that one
        }
      }
}

ExperimentService::~ExperimentService() {
  runner_->shutdown();
  runner_.reset();
  store_.reset();
}

int64_t ExperimentService::insert(const ExperimentConfig& config, bool start) {
  const auto specs = expand_stages(config);
  store::ExperimentRecord e;
  e.name = config.name;
  e.config = config.canonical();
  e.config_hash = store::sha256_hex(e.config);
  std::vector<store::StageRecord> stages;
  for (const auto& s : specs) {
    store::StageRecord r;
    r.key = s.key;
    r.kind = s.kind;
    r.hash = s.hash;
    r.config = s.config.dump();
    r.deps = json(s.deps).dump();
    stages.push_back(r);
  }
  const int64_t id = store_->create_experiment(e, stages);
  if (start) runner_->start(id);
  return id;
}

int64_t ExperimentService::create(const json& config, bool start) {
  return insert(parse_config(config), start);
}

int64_t ExperimentService::create_or_resume(const json& config, bool* resumed) {
  const auto c = parse_config(config);
  if (auto e = store_->find_unfinished(store::sha256_hex(c.canonical()))) {
    runner_->start(e->id);
    if (resumed) *resumed = true;
    return e->id;
  }
  if (resumed) *resumed = false;
  return insert(c, true);
}

void ExperimentService::start(int64_t id) { runner_->start(id); }
void ExperimentService::cancel(int64_t id) { runner_->cancel(id); }
bool ExperimentService::is_running(int64_t id) { return runner_->is_active(id); }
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
