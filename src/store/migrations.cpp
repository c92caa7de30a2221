// Numbered schema steps of the run store (see migrations.h). Never edit a released step:
// add a new one, so that every older database follows the same path to the current schema.
#include "store/migrations.h"

#include <string>
#include <vector>

namespace gwrl::store {
namespace {

// Step 1: experiments, stages, metrics, artifacts, results, the stage cache.
const char* kStep1 = R"sql(
CREATE TABLE experiments(
  id INTEGER PRIMARY KEY, name TEXT NOT NULL, config TEXT NOT NULL, config_hash TEXT NOT NULL,
  status TEXT NOT NULL, created_at REAL NOT NULL, started_at REAL NOT NULL DEFAULT 0,
  finished_at REAL NOT NULL DEFAULT 0, error TEXT NOT NULL DEFAULT '');
CREATE TABLE stages(
  id INTEGER PRIMARY KEY,
  experiment_id INTEGER NOT NULL REFERENCES experiments(id) ON DELETE CASCADE,
  key TEXT NOT NULL, kind TEXT NOT NULL, hash TEXT NOT NULL, config TEXT NOT NULL,
  deps TEXT NOT NULL, status TEXT NOT NULL, progress REAL NOT NULL DEFAULT 0,
  started_at REAL NOT NULL DEFAULT 0, finished_at REAL NOT NULL DEFAULT 0,
  error TEXT NOT NULL DEFAULT '', attempts INTEGER NOT NULL DEFAULT 0,
  cached INTEGER NOT NULL DEFAULT 0, dir TEXT NOT NULL DEFAULT '',
  UNIQUE(experiment_id, key));
CREATE INDEX stages_hash ON stages(hash);
CREATE TABLE metrics(
  id INTEGER PRIMARY KEY, stage_id INTEGER NOT NULL REFERENCES stages(id) ON DELETE CASCADE,
  step INTEGER NOT NULL, name TEXT NOT NULL, value REAL NOT NULL, time REAL NOT NULL);
CREATE INDEX metrics_stage ON metrics(stage_id, id);
CREATE TABLE artifacts(
  id INTEGER PRIMARY KEY, stage_id INTEGER NOT NULL REFERENCES stages(id) ON DELETE CASCADE,
  name TEXT NOT NULL, path TEXT NOT NULL, size INTEGER NOT NULL, sha256 TEXT NOT NULL,
  UNIQUE(stage_id, name));
CREATE TABLE results(
  id INTEGER PRIMARY KEY,
  experiment_id INTEGER NOT NULL REFERENCES experiments(id) ON DELETE CASCADE,
  stage_id INTEGER NOT NULL REFERENCES stages(id) ON DELETE CASCADE,
  env TEXT NOT NULL, regime TEXT NOT NULL, model TEXT NOT NULL, algorithm TEXT NOT NULL,
  seed INTEGER NOT NULL, train_modality TEXT NOT NULL, test_modality TEXT NOT NULL,
  episodes INTEGER NOT NULL, mean_return REAL NOT NULL, random_return REAL NOT NULL,
  normalised_return REAL NOT NULL);
CREATE INDEX results_experiment ON results(experiment_id);
CREATE TABLE cache(hash TEXT PRIMARY KEY, kind TEXT NOT NULL, dir TEXT NOT NULL,
                   created_at REAL NOT NULL);
)sql";

// Step 2: crash recovery. Which process owns a running experiment (and whether it is
// alive), and a log of every execution of a stage, so "no stage ran twice" is checkable.
const char* kStep2 = R"sql(
ALTER TABLE experiments ADD COLUMN owner_pid INTEGER NOT NULL DEFAULT 0;
ALTER TABLE experiments ADD COLUMN heartbeat_at REAL NOT NULL DEFAULT 0;
CREATE TABLE stage_runs(
  id INTEGER PRIMARY KEY, stage_id INTEGER NOT NULL REFERENCES stages(id) ON DELETE CASCADE,
  pid INTEGER NOT NULL, started_at REAL NOT NULL, finished_at REAL NOT NULL DEFAULT 0,
  outcome TEXT NOT NULL DEFAULT '');
CREATE INDEX stage_runs_stage ON stage_runs(stage_id);
)sql";

// Step 3: where a stage runs when not in the controller's process ("slurm 123 RUNNING"),
// for the dashboard; the controller updates it as the batch scheduler reports.
const char* kStep3 = R"sql(
ALTER TABLE stages ADD COLUMN job TEXT NOT NULL DEFAULT '';
)sql";

// Step 4: failing-sensor result rows (their setting and its level; '' for the paper's).
const char* kStep4 = R"sql(
ALTER TABLE results ADD COLUMN sensor TEXT NOT NULL DEFAULT '';
ALTER TABLE results ADD COLUMN level REAL NOT NULL DEFAULT 0;
)sql";

// Step 5: where an experiment's stages run (the executor block, JSON; '' when never
// chosen), kept out of the config and its hash so that a resume reuses it.
const char* kStep5 = R"sql(
ALTER TABLE experiments ADD COLUMN executor TEXT NOT NULL DEFAULT '';
)sql";

const std::vector<const char*>& steps() {
  static const std::vector<const char*> s = {kStep1, kStep2, kStep3, kStep4, kStep5};
  return s;
}

}  // namespace

int latest_schema_version() { return int(steps().size()); }

int schema_version(Database& db) {
  auto t =
      db.prepare("SELECT count(*) FROM sqlite_master WHERE type='table' AND name='schema_version'");
  t.step();
  if (t.column_int(0) == 0) return 0;
  auto s = db.prepare("SELECT max(version) FROM schema_version");
  return s.step() && !s.column_is_null(0) ? int(s.column_int(0)) : 0;
}

void migrate(Database& db, int target) {
  if (target < 0) target = latest_schema_version();
  db.exec(
      "CREATE TABLE IF NOT EXISTS schema_version(version INTEGER PRIMARY KEY, applied_at REAL)");
  const int current = schema_version(db);
  if (current > latest_schema_version())
    throw StoreError("run store " + db.path() + " has schema version " + std::to_string(current) +
                     ", newer than this gwrl understands (" +
                     std::to_string(latest_schema_version()) + "): upgrade gwrl");
  for (int v = current + 1; v <= target; ++v) {
    Transaction tx(db);
    db.exec(steps()[v - 1]);
    db.prepare(
          "INSERT INTO schema_version(version, applied_at) VALUES(?, (julianday('now') - "
          "2440587.5) * 86400.0)")
        .bind(1, v)
        .run();
    tx.commit();
  }
}

}  // namespace gwrl::store
