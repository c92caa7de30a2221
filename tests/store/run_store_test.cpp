// The run store: schema migrations from an older version, experiments with stages,
// stage runs, atomic completion, metrics batching, cache entries and error reporting.
#include "store/run_store.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <thread>

#include "common/temp_dir.h"
#include "store/migrations.h"
#include "store/sha256.h"
#include "store/sqlite.h"

namespace fs = std::filesystem;
using namespace gwrl::store;

namespace {

// A fresh directory with the path of the store's database file in it.
struct StoreDir : gwrl::test::TempDir {
  StoreDir() : TempDir("store_test") {}
  std::string db() const { return (path / "gwrl.db").string(); }
};

StageRecord stage(const std::string& key, const std::string& hash) {
  StageRecord s;
  s.key = key;
  s.kind = "dataset";
  s.hash = hash;
  s.config = "{}";
  s.deps = "{}";
  return s;
}

int64_t make_experiment(RunStore& store) {
  ExperimentRecord e;
  e.name = "t";
  e.config = "{}";
  e.config_hash = "h";
  return store.create_experiment(e, {stage("a", "ha"), stage("b", "hb")});
}

}  // namespace

TEST(Sha256, KnownVectors) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// bind_all numbers positions from 1 in argument order, whatever the argument types.
TEST(Sqlite, BindAllBindsInOrder) {
  StoreDir t;
  Database db(t.db());
  db.exec("CREATE TABLE t(i INTEGER, d REAL, s TEXT, c TEXT)");
  db.prepare("INSERT INTO t VALUES(?,?,?,?)")
      .bind_all(int64_t(7), 2.5, std::string("str"), "lit")
      .run();
  auto s = db.prepare("SELECT i, d, s, c FROM t");
  ASSERT_TRUE(s.step());
  EXPECT_EQ(s.column_int(0), 7);
  EXPECT_EQ(s.column_double(1), 2.5);
  EXPECT_EQ(s.column_text(2), "str");
  EXPECT_EQ(s.column_text(3), "lit");
  EXPECT_FALSE(s.step());
}

TEST(RunStore, CreatesLatestSchema) {
  StoreDir t;
  RunStore store(t.db());
  EXPECT_EQ(store.schema_version(), latest_schema_version());
  EXPECT_GE(latest_schema_version(), 2);
}

TEST(RunStore, MigratesAnOlderSchemaKeepingRows) {
  StoreDir t;
  {
    Database db(t.db());
    migrate(db, 1);
    ASSERT_EQ(schema_version(db), 1);
    db.exec(
        "INSERT INTO experiments(name, config, config_hash, status, created_at) "
        "VALUES('old', '{}', 'x', 'done', 1.0)");
    db.exec(
        "INSERT INTO stages(experiment_id, key, kind, hash, config, deps, status) "
        "VALUES(1, 'dataset/a', 'dataset', 'h1', '{}', '{}', 'done')");
  }
  RunStore store(t.db());
  EXPECT_EQ(store.schema_version(), latest_schema_version());
  auto e = store.experiment(1);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->name, "old");
  EXPECT_EQ(e->owner_pid, 0);  // the column added by step 2 got its default
  auto stages = store.stages(1);
  ASSERT_EQ(stages.size(), 1u);
  EXPECT_EQ(stages[0].key, "dataset/a");
  EXPECT_TRUE(store.stage_runs(stages[0].id).empty());  // the table added by step 2 exists
}

// A store written by the gwrl before failing-sensor rows (step 3: a stage's Slurm job)
// upgrades in place to step 4: its result rows read back unchanged, as the paper's rows
// (no sensor setting, level 0), and the stage keeps its job.
TEST(RunStore, MigratesAStep3StoreKeepingResultRows) {
  StoreDir t;
  {
    Database db(t.db());
    migrate(db, 3);
    ASSERT_EQ(schema_version(db), 3);
    db.exec(
        "INSERT INTO experiments(name, config, config_hash, status, created_at) "
        "VALUES('old', '{}', 'x', 'done', 1.0)");
    db.exec(
        "INSERT INTO stages(experiment_id, key, kind, hash, config, deps, status, job) "
        "VALUES(1, 'eval/a', 'eval', 'h1', '{}', '{}', 'done', 'slurm 12 COMPLETED')");
    db.exec(
        "INSERT INTO results(experiment_id, stage_id, env, regime, model, algorithm, seed, "
        "train_modality, test_modality, episodes, mean_return, random_return, "
        "normalised_return) VALUES(1, 1, 'simple-shapes', 'full', 'gw', 'ppo', 3, 'attr', 'v', "
        "100, -544.25, -2244.5, 1700.25)");
  }
  RunStore store(t.db());
  EXPECT_EQ(store.schema_version(), latest_schema_version());
  EXPECT_GE(latest_schema_version(), 4);
  const auto stages = store.stages(1);
  ASSERT_EQ(stages.size(), 1u);
  EXPECT_EQ(stages[0].job, "slurm 12 COMPLETED");
  const auto rows = store.results(1);
  ASSERT_EQ(rows.size(), 1u);
  const ResultRow& r = rows[0];
  EXPECT_EQ(r.stage_id, stages[0].id);
  EXPECT_EQ(r.env, "simple-shapes");
  EXPECT_EQ(r.regime, "full");
  EXPECT_EQ(r.model, "gw");
  EXPECT_EQ(r.algorithm, "ppo");
  EXPECT_EQ(r.seed, 3);
  EXPECT_EQ(r.train_modality, "attr");
  EXPECT_EQ(r.test_modality, "v");
  EXPECT_EQ(r.episodes, 100);
  EXPECT_EQ(r.mean_return, -544.25);
  EXPECT_EQ(r.random_return, -2244.5);
  EXPECT_EQ(r.normalised_return, 1700.25);
  EXPECT_EQ(r.sensor, "");  // the columns added by step 4 got their defaults
  EXPECT_EQ(r.level, 0);
  // Step 5: the executor block an experiment ran with, none for an old one.
  EXPECT_EQ(store.experiment(1)->executor, "");
  store.set_experiment_executor(1, R"({"kind":"slurm","partition":"cpu"})");
  EXPECT_EQ(store.experiment(1)->executor, R"({"kind":"slurm","partition":"cpu"})");
}

TEST(RunStore, RefusesANewerSchema) {
  StoreDir t;
  {
    Database db(t.db());
    migrate(db);
    db.exec("INSERT INTO schema_version(version, applied_at) VALUES(999, 0)");
  }
  try {
    RunStore store(t.db());
    FAIL() << "opened a database from the future";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("newer than this gwrl"), std::string::npos);
  }
}

TEST(RunStore, CorruptFileIsAClearError) {
  StoreDir t;
  {
    std::ofstream out(t.db());
    out << std::string(8192, 'x');
  }
  try {
    RunStore store(t.db());
    FAIL() << "opened garbage";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("damaged"), std::string::npos) << e.what();
  }
}

TEST(RunStore, StageLifecycleAndAtomicCompletion) {
  StoreDir t;
  RunStore store(t.db());
  const int64_t id = make_experiment(store);
  auto stages = store.stages(id);
  ASSERT_EQ(stages.size(), 2u);
  EXPECT_EQ(stages[0].status, "pending");

  const int64_t run = store.start_stage(stages[0].id, 42);
  EXPECT_EQ(store.stage(stages[0].id)->status, "running");
  EXPECT_EQ(store.stage(stages[0].id)->attempts, 1);

  RunStore::Completion c;
  c.status = "done";
  c.dir = "cache/dataset-ha";
  c.artifacts = {{0, 0, "data.bin", "cache/dataset-ha/data.bin", 10, "abc"}};
  ResultRow r;
  r.env = "simple-shapes";
  r.regime = "full";
  r.model = "gw";
  r.algorithm = "ppo";
  r.train_modality = "attr";
  r.test_modality = "v";
  r.episodes = 5;
  r.mean_return = -300;
  r.random_return = -2000;
  r.normalised_return = 1700;
  c.results = {r};
  c.cache_entry = CacheEntry{"ha", "dataset", "cache/dataset-ha", 0};
  const uint64_t v = store.version();
  store.finish_stage(stages[0].id, run, c);
  EXPECT_GT(store.version(), v);

  auto s = *store.stage(stages[0].id);
  EXPECT_EQ(s.status, "done");
  EXPECT_DOUBLE_EQ(s.progress, 1.0);
  EXPECT_EQ(s.dir, "cache/dataset-ha");
  ASSERT_EQ(store.artifacts(s.id).size(), 1u);
  EXPECT_EQ(store.artifacts(s.id)[0].sha256, "abc");
  ASSERT_EQ(store.results(id).size(), 1u);
  EXPECT_EQ(store.results(id)[0].experiment_id, id);
  EXPECT_DOUBLE_EQ(store.results(id)[0].normalised_return, 1700);
  ASSERT_TRUE(store.cache_lookup("ha"));
  EXPECT_EQ(store.cache_lookup("ha")->dir, "cache/dataset-ha");
  EXPECT_FALSE(store.cache_lookup("hb"));
  auto runs = store.stage_runs(s.id);
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].outcome, "done");
  EXPECT_EQ(runs[0].pid, 42);
}

// A reused output's metrics are those of the newest stage that computed it: done and not
// cached, in any experiment; none while only reused or unfinished stages hold the hash.
TEST(RunStore, StageThatComputedIsTheNewestDoneStageNotReused) {
  StoreDir t;
  RunStore store(t.db());
  auto finish = [&](int64_t stage_id, bool cached) {
    RunStore::Completion c;
    c.status = "done";
    c.cached = cached;
    store.finish_stage(stage_id, cached ? 0 : store.start_stage(stage_id, 1), c);
  };
  const auto first = store.stages(make_experiment(store));
  EXPECT_FALSE(store.stage_that_computed("ha"));  // pending
  finish(first[0].id, true);
  EXPECT_FALSE(store.stage_that_computed("ha"));  // only reused
  finish(first[1].id, false);
  EXPECT_EQ(store.stage_that_computed("hb"), first[1].id);
  const auto second = store.stages(make_experiment(store));
  finish(second[0].id, false);
  finish(second[1].id, true);
  EXPECT_EQ(store.stage_that_computed("ha"), second[0].id);
  EXPECT_EQ(store.stage_that_computed("hb"), first[1].id);  // the second only reused it
  EXPECT_FALSE(store.stage_that_computed("hc"));
}

TEST(RunStore, ResetPutsInterruptedStagesBackToPending) {
  StoreDir t;
  RunStore store(t.db());
  const int64_t id = make_experiment(store);
  auto stages = store.stages(id);
  store.start_stage(stages[0].id, 1);  // a process died while running it
  EXPECT_EQ(store.reset_unfinished_stages(id, false), 1);
  EXPECT_EQ(store.stage(stages[0].id)->status, "pending");
  EXPECT_EQ(store.stage_runs(stages[0].id)[0].outcome, "interrupted");
  EXPECT_EQ(store.stage(stages[1].id)->status, "pending");
}

TEST(RunStore, ARestartedStageTimesItsLastAttempt) {
  StoreDir t;
  RunStore store(t.db());
  const int64_t id = make_experiment(store);
  const int64_t sid = store.stages(id)[0].id;
  store.start_stage(sid, 1);
  const double first = store.stage(sid)->started_at;
  store.reset_unfinished_stages(id, false);  // the process died; a later one resumes
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  store.start_stage(sid, 2);
  const auto s = store.stage(sid);
  EXPECT_GT(s->started_at, first);
  EXPECT_EQ(s->attempts, 2);
  const auto runs = store.stage_runs(sid);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].started_at, first);
  EXPECT_EQ(runs[1].started_at, s->started_at);
}

TEST(RunStore, MetricsAreBufferedThenReadable) {
  StoreDir t;
  RunStore store(t.db());
  const int64_t id = make_experiment(store);
  const int64_t sid = store.stages(id)[0].id;
  auto sink = store.metrics_sink(sid);
  for (int i = 0; i < 5000; ++i) sink(i, i % 2 ? "loss" : "return", double(i));
  store.flush_metrics();
  auto all = store.metrics(sid);
  ASSERT_EQ(all.size(), 5000u);
  EXPECT_EQ(all[10].step, 10);
  EXPECT_EQ(all[10].name, "return");
  auto newer = store.metrics(sid, all[4990].id);
  EXPECT_EQ(newer.size(), 9u);
  EXPECT_EQ(store.metric_names(sid), (std::vector<std::string>{"loss", "return"}));
}

// SQLite stores NaN as NULL, which the schema refuses; one such point used to fail every
// later flush of the whole buffer (a standard run died of an A2C explained_variance NaN).
TEST(RunStore, NonFiniteMetricsAreDroppedAndPoisonNothing) {
  StoreDir t;
  RunStore store(t.db());
  const int64_t id = make_experiment(store);
  const int64_t sid = store.stages(id)[0].id;
  auto sink = store.metrics_sink(sid);
  sink(1, "train/explained_variance", std::numeric_limits<double>::quiet_NaN());
  sink(1, "loss", 0.5);
  sink(2, "loss", std::numeric_limits<double>::infinity());
  sink(3, "loss", 0.25);
  EXPECT_NO_THROW(store.flush_metrics());
  const auto all = store.metrics(sid);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].step, 1);
  EXPECT_EQ(all[1].value, 0.25);
  EXPECT_NO_THROW(store.set_experiment_status(id, "done"));
}

TEST(RunStore, MetricsFlushOnTheirOwnWithinSeconds) {
  StoreDir t;
  RunStore store(t.db());
  const int64_t id = make_experiment(store);
  const int64_t sid = store.stages(id)[0].id;
  store.record_metric(sid, 1, "x", 1.0);
  // A second connection sees the point only once the background flush committed it.
  bool seen = false;
  for (int i = 0; i < 100 && !seen; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    RunStore other(t.db());
    seen = other.metrics(sid).size() == 1;
  }
  EXPECT_TRUE(seen);
}

TEST(RunStore, ConcurrentWritersStayConsistent) {
  StoreDir t;
  RunStore store(t.db());
  const int64_t id = make_experiment(store);
  const int64_t sid = store.stages(id)[0].id;
  std::vector<std::thread> threads;
  for (int k = 0; k < 4; ++k)
    threads.emplace_back([&, k] {
      const std::string name(1, char('a' + k));
      for (int i = 0; i < 200; ++i) {
        store.record_metric(sid, i, name, i);
        store.set_stage_progress(sid, i / 200.0);
        store.stages(id);
      }
    });
  for (auto& th : threads) th.join();
  store.flush_metrics();
  EXPECT_EQ(store.metrics(sid).size(), 800u);
}

TEST(RunStore, DeleteExperimentRemovesEverything) {
  StoreDir t;
  RunStore store(t.db());
  const int64_t id = make_experiment(store);
  const int64_t sid = store.stages(id)[0].id;
  store.record_metric(sid, 1, "x", 1);
  store.delete_experiment(id);
  EXPECT_FALSE(store.experiment(id));
  EXPECT_TRUE(store.stages(id).empty());
  EXPECT_TRUE(store.metrics(sid).empty());
}
