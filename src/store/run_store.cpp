// The run store over SQLite (see run_store.h).
#include "store/run_store.h"

#include <chrono>
#include <cmath>

#include "store/migrations.h"

namespace gwrl::store {
namespace {

const char* kExperimentCols =
    "id, name, config, config_hash, status, created_at, started_at, finished_at, error, owner_pid, "
    "heartbeat_at, executor";

ExperimentRecord read_experiment(Statement& s) {
  ExperimentRecord e;
  e.id = s.column_int(0);
  e.name = s.column_text(1);
  e.config = s.column_text(2);
  e.config_hash = s.column_text(3);
  e.status = s.column_text(4);
  e.created_at = s.column_double(5);
  e.started_at = s.column_double(6);
  e.finished_at = s.column_double(7);
  e.error = s.column_text(8);
  e.owner_pid = s.column_int(9);
  e.heartbeat_at = s.column_double(10);
  e.executor = s.column_text(11);
  return e;
}

const char* kStageCols =
    "id, experiment_id, key, kind, hash, config, deps, status, progress, started_at, finished_at, "
    "error, attempts, cached, dir, job";

StageRecord read_stage(Statement& s) {
  StageRecord r;
  r.id = s.column_int(0);
  r.experiment_id = s.column_int(1);
  r.key = s.column_text(2);
  r.kind = s.column_text(3);
  r.hash = s.column_text(4);
  r.config = s.column_text(5);
  r.deps = s.column_text(6);
  r.status = s.column_text(7);
  r.progress = s.column_double(8);
  r.started_at = s.column_double(9);
  r.finished_at = s.column_double(10);
  r.error = s.column_text(11);
  r.attempts = s.column_int(12);
  r.cached = s.column_int(13) != 0;
  r.dir = s.column_text(14);
  r.job = s.column_text(15);
  return r;
}

ArtifactRecord read_artifact(Statement& s) {
  ArtifactRecord a;
  a.id = s.column_int(0);
  a.stage_id = s.column_int(1);
  a.name = s.column_text(2);
  a.path = s.column_text(3);
  a.size = s.column_int(4);
  a.sha256 = s.column_text(5);
  return a;
}

ResultRow read_result(Statement& s) {
  ResultRow r;
  r.id = s.column_int(0);
  r.experiment_id = s.column_int(1);
  r.stage_id = s.column_int(2);
  r.env = s.column_text(3);
  r.regime = s.column_text(4);
  r.model = s.column_text(5);
  r.algorithm = s.column_text(6);
  r.seed = s.column_int(7);
  r.train_modality = s.column_text(8);
  r.test_modality = s.column_text(9);
  r.episodes = s.column_int(10);
  r.mean_return = s.column_double(11);
  r.random_return = s.column_double(12);
  r.normalised_return = s.column_double(13);
  r.sensor = s.column_text(14);
  r.level = s.column_double(15);
  return r;
}

StageRun read_stage_run(Statement& s) {
  return {s.column_int(0),    s.column_int(1),    s.column_int(2),
          s.column_double(3), s.column_double(4), s.column_text(5)};
}

MetricPoint read_metric(Statement& s) {
  return {s.column_int(0),  s.column_int(1),    s.column_int(2),
          s.column_text(3), s.column_double(4), s.column_double(5)};
}

CacheEntry read_cache_entry(Statement& s) {
  return CacheEntry{s.column_text(0), s.column_text(1), s.column_text(2), s.column_double(3)};
}

std::string read_name(Statement& s) { return s.column_text(0); }

// The statements are cached and reused, so each query leaves its statement reset (its
// bindings cleared, no read lock held) however many rows it read.
template <class Read>
auto first_row(Statement& s, Read read) -> std::optional<decltype(read(s))> {
  std::optional<decltype(read(s))> r;
  if (s.step()) r = read(s);
  s.reset();
  return r;
}

template <class Read>
auto all_rows(Statement& s, Read read) -> std::vector<decltype(read(s))> {
  std::vector<decltype(read(s))> out;
  while (s.step()) out.push_back(read(s));
  s.reset();
  return out;
}

}  // namespace

double now_seconds() {
  using namespace std::chrono;
  return duration<double>(system_clock::now().time_since_epoch()).count();
}

RunStore::RunStore(const std::string& db_path) : db_(std::make_unique<Database>(db_path)) {
  migrate(*db_);
  flusher_ = std::thread([this] { flusher_loop(); });
}

RunStore::~RunStore() {
  {
    std::lock_guard lk(mu_);
    stopping_ = true;
  }
  flusher_cv_.notify_all();
  flusher_.join();
  std::lock_guard lk(mu_);
  try {
    flush_locked();
  } catch (...) {
    // Nothing to report to from a destructor; the points are lost, committed data is not.
  }
  cache_.clear();
}

Statement& RunStore::stmt(const std::string& sql) {
  auto& slot = cache_[sql];
  if (!slot) slot = std::make_unique<Statement>(*db_, sql);
  slot->reset();
  return *slot;
}

void RunStore::bump() {
  {
    std::lock_guard lk(change_mu_);
    version_.fetch_add(1);
  }
  change_cv_.notify_all();
}

uint64_t RunStore::wait_for_change(uint64_t since, int timeout_ms) {
  std::unique_lock lk(change_mu_);
  change_cv_.wait_for(lk, std::chrono::milliseconds(timeout_ms),
                      [&] { return version_.load() > since; });
  return version_.load();
}

int RunStore::schema_version() {
  std::lock_guard lk(mu_);
  return store::schema_version(*db_);
}

// ---------------------------------------------------------------- experiments

int64_t RunStore::create_experiment(const ExperimentRecord& e,
                                    const std::vector<StageRecord>& stages) {
  int64_t id;
  {
    std::lock_guard lk(mu_);
    Transaction tx(*db_);
    stmt("INSERT INTO experiments(name, config, config_hash, status, created_at) VALUES(?,?,?,?,?)")
        .bind_all(e.name, e.config, e.config_hash, "pending", now_seconds())
        .run();
    id = db_->last_insert_id();
    auto& ins = stmt(
        "INSERT INTO stages(experiment_id, key, kind, hash, config, deps, status, dir) "
        "VALUES(?,?,?,?,?,?,'pending',?)");
    for (const auto& s : stages) {
      ins.reset();
      ins.bind_all(id, s.key, s.kind, s.hash, s.config, s.deps, s.dir).run();
    }
    tx.commit();
  }
  bump();
  return id;
}

std::optional<ExperimentRecord> RunStore::experiment(int64_t id) {
  std::lock_guard lk(mu_);
  return first_row(
      stmt(std::string("SELECT ") + kExperimentCols + " FROM experiments WHERE id=?").bind(1, id),
      read_experiment);
}

std::vector<ExperimentRecord> RunStore::experiments() {
  std::lock_guard lk(mu_);
  return all_rows(
      stmt(std::string("SELECT ") + kExperimentCols + " FROM experiments ORDER BY id DESC"),
      read_experiment);
}

std::optional<ExperimentRecord> RunStore::find_unfinished(const std::string& config_hash) {
  std::lock_guard lk(mu_);
  auto& s =
      stmt(std::string("SELECT ") + kExperimentCols +
           " FROM experiments WHERE config_hash=? AND status!='done' ORDER BY id DESC LIMIT 1");
  return first_row(s.bind(1, config_hash), read_experiment);
}

void RunStore::set_experiment_status(int64_t id, const std::string& status,
                                     const std::string& error) {
  {
    std::lock_guard lk(mu_);
    const double t = now_seconds();
    const bool ended = experiment_ended(status);
    stmt(
        "UPDATE experiments SET status=?, error=?, "
        "started_at=CASE WHEN ?='running' AND started_at=0 THEN ? ELSE started_at END, "
        "finished_at=CASE WHEN ? THEN ? ELSE 0 END WHERE id=?")
        .bind_all(status, error, status, t, int64_t(ended), t, id)
        .run();
  }
  bump();
}

void RunStore::set_experiment_executor(int64_t id, const std::string& executor) {
  {
    std::lock_guard lk(mu_);
    stmt("UPDATE experiments SET executor=? WHERE id=?").bind_all(executor, id).run();
  }
  bump();
}

void RunStore::set_experiment_owner(int64_t id, int64_t pid) {
  {
    std::lock_guard lk(mu_);
    stmt("UPDATE experiments SET owner_pid=?, heartbeat_at=? WHERE id=?")
        .bind_all(pid, now_seconds(), id)
        .run();
  }
  bump();
}

void RunStore::heartbeat(int64_t id) {
  std::lock_guard lk(mu_);
  stmt("UPDATE experiments SET heartbeat_at=? WHERE id=?").bind_all(now_seconds(), id).run();
}

void RunStore::delete_experiment(int64_t id) {
  {
    std::lock_guard lk(mu_);
    flush_locked();
    Transaction tx(*db_);
    stmt("DELETE FROM experiments WHERE id=?").bind(1, id).run();
    tx.commit();
  }
  bump();
}

// ---------------------------------------------------------------- stages

std::vector<StageRecord> RunStore::stages(int64_t experiment_id) {
  std::lock_guard lk(mu_);
  auto& s =
      stmt(std::string("SELECT ") + kStageCols + " FROM stages WHERE experiment_id=? ORDER BY id");
  return all_rows(s.bind(1, experiment_id), read_stage);
}

std::optional<StageRecord> RunStore::stage(int64_t stage_id) {
  std::lock_guard lk(mu_);
  return first_row(
      stmt(std::string("SELECT ") + kStageCols + " FROM stages WHERE id=?").bind(1, stage_id),
      read_stage);
}

std::optional<int64_t> RunStore::stage_that_computed(const std::string& hash) {
  std::lock_guard lk(mu_);
  auto& s = stmt(
      "SELECT id FROM stages WHERE hash=? AND status='done' AND cached=0 ORDER BY id DESC "
      "LIMIT 1");
  return first_row(s.bind(1, hash), [](Statement& r) { return r.column_int(0); });
}

// started_at is this attempt's start (every attempt is in stage_runs): a stage resumed
// after an interruption would otherwise report the gap as its time, and teach the time
// estimates (experiment/time_left.h) that its kind takes that long.
int64_t RunStore::start_stage(int64_t stage_id, int64_t pid) {
  int64_t run_id;
  {
    std::lock_guard lk(mu_);
    Transaction tx(*db_);
    const double t = now_seconds();
    stmt(
        "UPDATE stages SET status='running', attempts=attempts+1, error='', started_at=? "
        "WHERE id=?")
        .bind_all(t, stage_id)
        .run();
    stmt("INSERT INTO stage_runs(stage_id, pid, started_at) VALUES(?,?,?)")
        .bind_all(stage_id, pid, t)
        .run();
    run_id = db_->last_insert_id();
    tx.commit();
  }
  bump();
  return run_id;
}

void RunStore::finish_stage(int64_t stage_id, int64_t run_id, const Completion& c) {
  {
    std::lock_guard lk(mu_);
    flush_locked();
    Transaction tx(*db_);
    const double t = now_seconds();
    const bool done = c.status == "done";
    stmt(
        "UPDATE stages SET status=?, error=?, cached=?, "
        "progress=CASE WHEN ? THEN 1 ELSE progress END, "
        "finished_at=?, dir=CASE WHEN ?='' THEN dir ELSE ? END WHERE id=?")
        .bind_all(c.status, c.error, int64_t(c.cached), int64_t(done), t, c.dir, c.dir, stage_id)
        .run();
    if (run_id > 0)
      stmt("UPDATE stage_runs SET finished_at=?, outcome=? WHERE id=?")
          .bind_all(t, c.status == "pending" ? "interrupted" : c.status, run_id)
          .run();
    if (done) {
      stmt("DELETE FROM artifacts WHERE stage_id=?").bind(1, stage_id).run();
      auto& ins =
          stmt("INSERT INTO artifacts(stage_id, name, path, size, sha256) VALUES(?,?,?,?,?)");
      for (const auto& a : c.artifacts) {
        ins.reset();
        ins.bind_all(stage_id, a.name, a.path, a.size, a.sha256).run();
      }
      stmt("DELETE FROM results WHERE stage_id=?").bind(1, stage_id).run();
      auto& res = stmt(
          "INSERT INTO results(experiment_id, stage_id, env, regime, model, algorithm, seed, "
          "train_modality, test_modality, episodes, mean_return, random_return, normalised_return, "
          "sensor, level) "
          "SELECT experiment_id, id, ?,?,?,?,?,?,?,?,?,?,?,?,? FROM stages WHERE id=?");
      for (const auto& r : c.results) {
        res.reset();
        res.bind_all(r.env, r.regime, r.model, r.algorithm, r.seed, r.train_modality,
                     r.test_modality, r.episodes, r.mean_return, r.random_return,
                     r.normalised_return, r.sensor, r.level, stage_id)
            .run();
      }
      if (c.cache_entry)
        stmt("INSERT OR REPLACE INTO cache(hash, kind, dir, created_at) VALUES(?,?,?,?)")
            .bind_all(c.cache_entry->hash, c.cache_entry->kind, c.cache_entry->dir, t)
            .run();
    }
    tx.commit();
  }
  bump();
}

void RunStore::set_stage_progress(int64_t stage_id, double progress) {
  {
    std::lock_guard lk(mu_);
    stmt("UPDATE stages SET progress=? WHERE id=?").bind_all(progress, stage_id).run();
  }
  bump();
}

void RunStore::set_stage_job(int64_t stage_id, const std::string& job) {
  {
    std::lock_guard lk(mu_);
    stmt("UPDATE stages SET job=? WHERE id=?").bind_all(job, stage_id).run();
  }
  bump();
}

void RunStore::reopen_stage(int64_t stage_id, const std::string& reason) {
  {
    std::lock_guard lk(mu_);
    stmt(
        "UPDATE stages SET status='pending', error=?, progress=0, cached=0, started_at=0, "
        "finished_at=0 WHERE id=?")
        .bind_all(reason, stage_id)
        .run();
  }
  bump();
}

int RunStore::reset_unfinished_stages(int64_t experiment_id, bool include_failed) {
  int n;
  {
    std::lock_guard lk(mu_);
    Transaction tx(*db_);
    stmt(
        "UPDATE stage_runs SET outcome='interrupted', finished_at=? WHERE outcome='' AND stage_id "
        "IN (SELECT id FROM stages WHERE experiment_id=?)")
        .bind_all(now_seconds(), experiment_id)
        .run();
    stmt(
        "UPDATE stages SET status='pending', error='' WHERE experiment_id=? AND (status IN "
        "('running','cancelled','blocked') OR (? AND status='failed'))")
        .bind_all(experiment_id, int64_t(include_failed))
        .run();
    n = db_->changes();
    tx.commit();
  }
  bump();
  return n;
}

std::vector<StageRun> RunStore::stage_runs(int64_t stage_id) {
  std::lock_guard lk(mu_);
  auto& s = stmt(
      "SELECT id, stage_id, pid, started_at, finished_at, outcome FROM stage_runs "
      "WHERE stage_id=? ORDER BY id");
  return all_rows(s.bind(1, stage_id), read_stage_run);
}

// ---------------------------------------------------------------- cache

std::optional<CacheEntry> RunStore::cache_lookup(const std::string& hash) {
  std::lock_guard lk(mu_);
  auto& s = stmt("SELECT hash, kind, dir, created_at FROM cache WHERE hash=?");
  return first_row(s.bind(1, hash), read_cache_entry);
}

void RunStore::cache_remove(const std::string& hash) {
  std::lock_guard lk(mu_);
  stmt("DELETE FROM cache WHERE hash=?").bind(1, hash).run();
}

std::vector<CacheEntry> RunStore::cache_entries() {
  std::lock_guard lk(mu_);
  return all_rows(stmt("SELECT hash, kind, dir, created_at FROM cache ORDER BY dir"),
                  read_cache_entry);
}

// ---------------------------------------------------------------- metrics

void RunStore::record_metric(int64_t stage_id, int64_t step, std::string_view name, double value) {
  // SQLite would store NaN as NULL, which metrics.value refuses, failing the whole batch.
  if (!std::isfinite(value)) return;
  std::lock_guard lk(mu_);
  pending_metrics_.push_back({0, stage_id, step, std::string(name), value, now_seconds()});
  if (pending_metrics_.size() >= 20000) flush_locked();
}

MetricsSink RunStore::metrics_sink(int64_t stage_id) {
  return [this, stage_id](int64_t step, std::string_view name, double value) {
    record_metric(stage_id, step, name, value);
  };
}

void RunStore::flush_locked() {
  if (pending_metrics_.empty()) return;
  Transaction tx(*db_);
  auto& ins = stmt("INSERT INTO metrics(stage_id, step, name, value, time) VALUES(?,?,?,?,?)");
  for (const auto& m : pending_metrics_) {
    ins.reset();
    ins.bind_all(m.stage_id, m.step, m.name, m.value, m.time).run();
  }
  tx.commit();
  pending_metrics_.clear();
  bump();
}

void RunStore::flush_metrics() {
  std::lock_guard lk(mu_);
  flush_locked();
}

void RunStore::flusher_loop() {
  std::unique_lock lk(mu_);
  while (!stopping_) {
    flusher_cv_.wait_for(lk, std::chrono::seconds(1));
    if (stopping_) break;
    try {
      flush_locked();
    } catch (...) {
      // A failed flush (disk full) keeps the points buffered for the next attempt, but
      // not without bound.
      if (pending_metrics_.size() > 200000) pending_metrics_.clear();
    }
  }
}

std::vector<MetricPoint> RunStore::metrics(int64_t stage_id, int64_t since, int64_t limit) {
  std::lock_guard lk(mu_);
  auto& s = stmt(
      "SELECT id, stage_id, step, name, value, time FROM metrics WHERE stage_id=? AND id>? "
      "ORDER BY id LIMIT ?");
  return all_rows(s.bind_all(stage_id, since, limit), read_metric);
}

std::vector<std::string> RunStore::metric_names(int64_t stage_id) {
  std::lock_guard lk(mu_);
  auto& s = stmt("SELECT DISTINCT name FROM metrics WHERE stage_id=? ORDER BY name");
  return all_rows(s.bind(1, stage_id), read_name);
}

std::set<std::pair<std::string, int64_t>> RunStore::metric_keys(int64_t stage_id) {
  std::lock_guard lk(mu_);
  flush_locked();
  auto& s = stmt("SELECT DISTINCT name, step FROM metrics WHERE stage_id=?");
  const auto rows = all_rows(s.bind(1, stage_id), [](Statement& r) {
    return std::make_pair(r.column_text(0), int64_t(r.column_int(1)));
  });
  return {rows.begin(), rows.end()};
}

// ---------------------------------------------------------------- artifacts, results

std::vector<ArtifactRecord> RunStore::artifacts(int64_t stage_id) {
  std::lock_guard lk(mu_);
  auto& s = stmt(
      "SELECT id, stage_id, name, path, size, sha256 FROM artifacts WHERE stage_id=? ORDER BY "
      "name");
  return all_rows(s.bind(1, stage_id), read_artifact);
}

std::vector<ArtifactRecord> RunStore::experiment_artifacts(int64_t experiment_id) {
  std::lock_guard lk(mu_);
  auto& s = stmt(
      "SELECT a.id, a.stage_id, a.name, a.path, a.size, a.sha256 FROM artifacts a "
      "JOIN stages s ON s.id=a.stage_id WHERE s.experiment_id=? ORDER BY a.stage_id, a.name");
  return all_rows(s.bind(1, experiment_id), read_artifact);
}

std::optional<ArtifactRecord> RunStore::artifact(int64_t artifact_id) {
  std::lock_guard lk(mu_);
  auto& s = stmt("SELECT id, stage_id, name, path, size, sha256 FROM artifacts WHERE id=?");
  return first_row(s.bind(1, artifact_id), read_artifact);
}

std::vector<ResultRow> RunStore::results(int64_t experiment_id) {
  std::lock_guard lk(mu_);
  auto& s = stmt(
      "SELECT id, experiment_id, stage_id, env, regime, model, algorithm, seed, train_modality, "
      "test_modality, episodes, mean_return, random_return, normalised_return, sensor, level "
      "FROM results WHERE experiment_id=? ORDER BY sensor, level, env, regime, model, algorithm, "
      "train_modality, test_modality, seed");
  return all_rows(s.bind(1, experiment_id), read_result);
}

}  // namespace gwrl::store
