// The job runner on a tiny experiment (real dataset/random/report executors, small
// training stand-ins): a full run, cache reuse across experiments, reuse of exactly the
// unchanged stages, cancellation and resume, failure propagation, and refusal of an
// invalid config before anything is stored.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "common/result_row.h"
#include "experiment/results.h"
#include "experiment/service.h"
#include "experiment/stage_files.h"
#include "stage_fixtures.h"
#include "store/sqlite.h"

using namespace gwrl;
using namespace gwrl::experiment;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

json tiny() {
  return json::parse(R"({
    "name": "tiny",
    "environments": {"simple-shapes": {"algorithms": ["ppo"], "dataset": {"size": 128, "held_out": 16},
                                       "ppo": {"timesteps": 1000}}},
    "regimes": ["full", "low"],
    "representations": ["attr", "gw", "avae"],
    "train_modalities": ["attr", "v"],
    "seeds": 1,
    "eval_episodes": 2
  })");
}

int total_runs(ExperimentService& s, int64_t id) {
  int n = 0;
  for (const auto& st : s.stages(id)) n += int(s.store().stage_runs(st.id).size());
  return n;
}

std::map<std::string, int> runs_by_kind(ExperimentService& s, int64_t id) {
  std::map<std::string, int> m;
  for (const auto& st : s.stages(id)) m[st.kind] += int(s.store().stage_runs(st.id).size());
  return m;
}

}  // namespace

TEST(Runner, RunsATinyExperimentToTheEnd) {
  test::TempDir dir("runner");
  ExperimentService s(test::fixture_options(dir.str()));
  const int64_t id = s.create(tiny());
  s.wait(id);
  auto sum = s.summary(id);
  EXPECT_EQ(sum.experiment.status, "done") << sum.experiment.error;
  EXPECT_EQ(sum.done, sum.total);
  EXPECT_EQ(total_runs(s, id), sum.total);  // each stage ran exactly once
  // attr: 1 policy x 1 test; gw, avae: 2 regimes x 2 train modalities x 2 tests
  const auto rows = s.results(id);
  EXPECT_EQ(rows.size(), 1u + 2 * 2 * 2 * 2);
  for (const auto& st : s.stages(id)) {
    EXPECT_TRUE(
        std::filesystem::exists(std::filesystem::path(dir.str()) / st.dir / "manifest.json"))
        << st.key;
    EXPECT_FALSE(s.artifacts(st.id).empty()) << st.key;
  }
  // Metrics and artifacts of a training stage are recorded.
  for (const auto& st : s.stages(id))
    if (st.kind == "policy") {
      EXPECT_EQ(s.metrics(st.id).size(), 10u);
      bool has_ckpt = false;
      for (const auto& a : s.artifacts(st.id)) {
        has_ckpt |= a.name == "checkpoint.txt";
        EXPECT_EQ(a.sha256.size(), 64u);
        EXPECT_TRUE(std::filesystem::exists(s.artifact_file(a)));
      }
      EXPECT_TRUE(has_ckpt);
    }
  // The report stage wrote the tables and figures.
  for (const auto& st : s.stages(id))
    if (st.kind == "report") {
      const auto d = std::filesystem::path(dir.str()) / st.dir;
      EXPECT_TRUE(std::filesystem::exists(d / "results.csv"));
      EXPECT_TRUE(std::filesystem::exists(d / "fig3_simple-shapes_ppo.svg"));
    }
}

TEST(Runner, ReusesCachedStagesAcrossExperiments) {
  test::TempDir dir("runner");
  ExperimentService s(test::fixture_options(dir.str()));
  const int64_t a = s.create(tiny());
  s.wait(a);
  ASSERT_EQ(s.get(a)->status, "done");

  const int64_t b = s.create(tiny());  // same config: nothing runs
  s.wait(b);
  auto sum = s.summary(b);
  EXPECT_EQ(sum.experiment.status, "done");
  EXPECT_EQ(sum.cached, sum.total);
  EXPECT_EQ(total_runs(s, b), 0);
  // Same results, attributed to the new experiment.
  auto ra = s.results(a), rb = s.results(b);
  ASSERT_EQ(ra.size(), rb.size());
  for (size_t i = 0; i < ra.size(); ++i) {
    EXPECT_EQ(rb[i].experiment_id, b);
    EXPECT_DOUBLE_EQ(ra[i].normalised_return, rb[i].normalised_return);
  }

  // Changing the policy budget recomputes policies, evals and the report only.
  auto changed = tiny();
  changed["environments"]["simple-shapes"]["ppo"]["timesteps"] = 2000;
  const int64_t c = s.create(changed);
  s.wait(c);
  ASSERT_EQ(s.get(c)->status, "done");
  auto runs = runs_by_kind(s, c);
  EXPECT_EQ(runs["dataset"], 0);
  EXPECT_EQ(runs["vae"], 0);
  EXPECT_EQ(runs["gw"], 0);
  EXPECT_EQ(runs["avae"], 0);
  EXPECT_EQ(runs["random"], 0);
  EXPECT_EQ(runs["policy"], 9);
  EXPECT_EQ(runs["eval"], 9);
  EXPECT_EQ(runs["report"], 1);
}

TEST(Runner, CreateOrResumeFindsTheUnfinishedExperiment) {
  test::TempDir dir("runner");
  int64_t id;
  {
    ExperimentService s(test::fixture_options(dir.str(), 20));
    id = s.create(tiny());
    // Let some stages finish, then shut down mid-run (stages go back to pending).
    while (s.summary(id).done < 5) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ExperimentService s(test::fixture_options(dir.str()));
  EXPECT_EQ(s.get(id)->status, "interrupted");
  bool resumed = false;
  EXPECT_EQ(s.create_or_resume(tiny(), &resumed), id);
  EXPECT_TRUE(resumed);
  s.wait(id);
  EXPECT_EQ(s.get(id)->status, "done");
  for (const auto& st : s.stages(id)) {
    const auto runs = s.store().stage_runs(st.id);
    ASSERT_GE(runs.size(), 1u) << st.key;
    int done = 0;
    for (const auto& r : runs) done += r.outcome == "done";
    EXPECT_EQ(done, 1) << st.key;  // finished once; an interrupted run may precede it
    for (size_t i = 0; i + 1 < runs.size(); ++i)
      EXPECT_EQ(runs[i].outcome, "interrupted") << st.key;
  }
}

TEST(Runner, CancelStopsAndStartResumesFromCheckpoints) {
  test::TempDir dir("runner");
  ExperimentService s(test::fixture_options(dir.str(), 40));
  const int64_t id = s.create(tiny());
  // Cancel while a training stage is part-way.
  int64_t partial_stage = 0;
  for (int i = 0; i < 2000 && !partial_stage; ++i) {
    for (const auto& st : s.stages(id))
      if (st.kind != "dataset" && st.status == "running" && st.progress > 0 && st.progress < 0.5)
        partial_stage = st.id;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_NE(partial_stage, 0);
  s.cancel(id);
  s.wait(id);
  EXPECT_EQ(s.get(id)->status, "cancelled");
  EXPECT_EQ(s.stage(partial_stage)->status, "cancelled");
  const auto points_before = s.metrics(partial_stage).size();
  EXPECT_LT(points_before, 10u);

  s.start(id);
  s.wait(id);
  EXPECT_EQ(s.get(id)->status, "done");
  // The resumed stage continued from its checkpoint: 10 steps in total, not 10 more.
  EXPECT_EQ(s.metrics(partial_stage).size(), 10u);
  EXPECT_EQ(s.store().stage_runs(partial_stage).size(), 2u);
}

// The crash window between a stage renaming its finished output into place and recording
// it: on resume the output is adopted (no re-execution) and recorded as a second run.
TEST(Runner, ResumeAdoptsAnOutputLeftInPlaceByADeadRun) {
  test::TempDir dir("runner");
  int64_t id, policy = 0;
  {
    ExperimentService s(test::fixture_options(dir.str()));
    id = s.create(tiny());
    s.wait(id);
    ASSERT_EQ(s.get(id)->status, "done");
    for (const auto& st : s.stages(id))
      if (st.kind == "policy" && !policy) policy = st.id;
  }
  {
    store::Database db((std::filesystem::path(dir.str()) / "gwrl.db").string());
    const std::string sid = std::to_string(policy);
    db.exec("UPDATE stages SET status='running' WHERE id=" + sid);
    db.exec("UPDATE stage_runs SET outcome='', finished_at=0 WHERE stage_id=" + sid);
    db.exec("DELETE FROM cache WHERE hash=(SELECT hash FROM stages WHERE id=" + sid + ")");
    db.exec("UPDATE experiments SET status='running' WHERE id=" + std::to_string(id));
  }
  ExperimentService s(test::fixture_options(dir.str()));
  s.start(id);
  s.wait(id);
  ASSERT_EQ(s.get(id)->status, "done") << s.get(id)->error;
  const auto runs = s.store().stage_runs(policy);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].outcome, "interrupted");
  EXPECT_EQ(runs[1].outcome, "done");
  EXPECT_EQ(s.stage(policy)->status, "done");
  EXPECT_EQ(s.metrics(policy).size(), 10u);  // not trained again
  EXPECT_FALSE(s.artifacts(policy).empty());
}

namespace {

// A tiny experiment run to the end, then its first GW policy's output truncated and the
// eval stage that reads it (and the report) set back to pending, as if the run had stopped
// before them while the policy's file was damaged since it finished.
struct DamagedEvalInput {
  int64_t id = 0;
  store::StageRecord policy, eval;
  std::vector<store::ResultRow> before;  // the undamaged run's rows
  fs::path output;                       // the policy's damaged file
  std::string good;                      // its content before the damage
};

void damage_an_eval_input(const std::string& dir, DamagedEvalInput& d) {
  {
    ExperimentService s(test::fixture_options(dir));
    d.id = s.create(tiny());
    s.wait(d.id);
    ASSERT_EQ(s.get(d.id)->status, "done");
    d.before = s.results(d.id);
    for (const auto& st : s.stages(d.id))
      if (st.kind == "policy" && st.key.find("/gw/") != std::string::npos && d.policy.id == 0)
        d.policy = st;
    for (const auto& st : s.stages(d.id))
      if (st.kind == "eval" && st.deps.find(d.policy.key) != std::string::npos) d.eval = st;
    ASSERT_NE(d.eval.id, 0) << d.policy.key;
  }
  const fs::path data(dir);
  {
    store::Database db((data / "gwrl.db").string());
    db.exec("UPDATE stages SET status='pending' WHERE id=" + std::to_string(d.eval.id) +
            " OR kind='report'");
    db.exec("DELETE FROM cache WHERE hash IN (SELECT hash FROM stages WHERE id=" +
            std::to_string(d.eval.id) + " OR kind='report')");
    db.exec("UPDATE experiments SET status='interrupted' WHERE id=" + std::to_string(d.id));
  }
  fs::remove_all(data / d.eval.dir);
  d.output = data / d.policy.dir / "output.txt";
  d.good = test::read_file(d.output);
  fs::resize_file(d.output, d.good.size() / 2);
}

}  // namespace

// A done stage's output damaged after it finished (a truncated file under its directory)
// is found when a dependent is about to read it: the damaged stage is computed again
// first, then the dependent runs on the repaired output, and the results are those of an
// undamaged run.
TEST(Runner, ADamagedInputIsComputedAgainBeforeItsDependentReadsIt) {
  test::TempDir dir("runner");
  DamagedEvalInput d;
  ASSERT_NO_FATAL_FAILURE(damage_an_eval_input(dir.str(), d));
  const auto& [id, policy, eval, before, output, good] = d;
  ExperimentService s(test::fixture_options(dir.str()));
  s.start(id);
  s.wait(id);
  ASSERT_EQ(s.get(id)->status, "done") << s.get(id)->error;
  EXPECT_EQ(s.store().stage_runs(policy.id).size(), 2u);  // computed again, once
  EXPECT_EQ(s.stage(policy.id)->status, "done");
  EXPECT_EQ(s.stage(policy.id)->error, "");
  EXPECT_EQ(test::read_file(output), good);
  EXPECT_EQ(test::returns_by_row(s.results(id)), test::returns_by_row(before));
}

namespace {

// Runs each stage here with the fixture executors and seals it, as every launcher does;
// right after sealing its `damage`-th run of stage `victim` (counted from 1), truncates
// the stage's output.txt: a file that changes between a stage's recompute and its
// dependent's check, as a failing disk or another process writing there would.
class DamagingLauncher final : public StageLauncher {
 public:
  DamagingLauncher(std::string victim, int damage) : victim_(std::move(victim)), damage_(damage) {}
  std::string name() const override { return "damaging"; }
  StageOutput run(StageContext& ctx, const std::function<bool()>&, const JobStateSink&) override {
    executors_.at(ctx.kind)(ctx);
    const json manifest = seal_stage_dir(ctx.out_dir, ctx.key, ctx.kind, ctx.hash, ctx.results);
    if (ctx.key == victim_ && ++runs_ == damage_) {
      const fs::path output = fs::path(ctx.out_dir) / "output.txt";
      fs::resize_file(output, fs::file_size(output) / 2);
    }
    return {manifest, ctx.results};
  }

 private:
  ExecutorMap executors_ = test::fixture_executors();
  std::string victim_;
  int damage_;
  int runs_ = 0;
};

}  // namespace

// The same damage as above, and the recomputed output damaged again before the dependent
// reads it: the dependent fails with an error naming the input and the file, the input
// is not recomputed in a loop, and the dependent never runs on it. Started again, the
// experiment gets one recompute again (the damage is gone this time) and ends as an
// undamaged run does.
TEST(Runner, AnInputDamagedAgainAfterItsRecomputeFailsItsDependentClearly) {
  test::TempDir dir("runner");
  DamagedEvalInput d;
  ASSERT_NO_FATAL_FAILURE(damage_an_eval_input(dir.str(), d));
  const auto& [id, policy, eval, before, output, good] = d;
  const fs::path data(dir.str());
  auto options = test::fixture_options(dir.str());
  options.launcher = std::make_shared<DamagingLauncher>(policy.key, 1);
  ExperimentService s(options);
  s.start(id);
  ASSERT_TRUE(s.runner().wait_for(id, 120000)) << "the experiment did not end";
  const auto e = s.get(id);
  EXPECT_EQ(e->status, "failed");
  const auto failed = s.stage(eval.id);
  EXPECT_EQ(failed->status, "failed");
  EXPECT_NE(
      failed->error.find("input " + policy.key + " is damaged again after it was computed again"),
      std::string::npos)
      << failed->error;
  EXPECT_NE(failed->error.find("output.txt"), std::string::npos) << failed->error;
  EXPECT_NE(e->error.find(eval.key), std::string::npos) << e->error;
  EXPECT_EQ(s.store().stage_runs(policy.id).size(), 2u);  // computed again once, not in a loop
  EXPECT_FALSE(fs::exists(data / eval.dir));              // and never read

  s.start(id);
  s.wait(id);
  ASSERT_EQ(s.get(id)->status, "done") << s.get(id)->error;
  EXPECT_EQ(s.store().stage_runs(policy.id).size(), 3u);
  EXPECT_EQ(test::read_file(output), good);
  EXPECT_EQ(test::returns_by_row(s.results(id)), test::returns_by_row(before));
}

TEST(OutputVerifier, NamesTheDamagedFileAndSeesChangesThatKeepSizeAndMtime) {
  test::TempDir dir("verifier");
  const fs::path d = dir.path / "stage";
  fs::create_directories(d / "sub");
  std::ofstream(d / "model.bin") << "0123456789";
  std::ofstream(d / "sub" / "data.bin") << "abcdef";
  seal_stage_dir(d, "k", "vae", "h", {});
  OutputVerifier v;
  EXPECT_EQ(v.mismatch(d), "");
  EXPECT_EQ(v.mismatch(d), "");  // from the stamps this time
  // Same size, mtime put back: the ctime still moves, so it is hashed again.
  const auto mtime = fs::last_write_time(d / "model.bin");
  std::ofstream(d / "model.bin") << "0123456788";
  fs::last_write_time(d / "model.bin", mtime);
  EXPECT_NE(v.mismatch(d).find("model.bin: its sha256 differs"), std::string::npos)
      << v.mismatch(d);
  std::ofstream(d / "model.bin") << "0123456789";
  EXPECT_EQ(v.mismatch(d), "");
  fs::resize_file(d / "sub" / "data.bin", 2);
  EXPECT_NE(v.mismatch(d).find("data.bin: 2 bytes, its manifest says 6"), std::string::npos)
      << v.mismatch(d);
  fs::remove(d / "sub" / "data.bin");
  EXPECT_NE(v.mismatch(d).find("data.bin is missing"), std::string::npos);
  fs::remove(d / "manifest.json");
  EXPECT_NE(v.mismatch(d).find("manifest.json is missing"), std::string::npos);
}

TEST(Runner, FailureBlocksDependentsAndKeepsOthersRunning) {
  test::TempDir dir("runner");
  auto o = test::fixture_options(dir.str());
  o.executors->at("avae") = [](StageContext& ctx) {
    if (ctx.config.at("regime") == "low") throw std::runtime_error("diverged");
    test::stepping_executor(2, 1)(ctx);
  };
  ExperimentService s(o);
  const int64_t id = s.create(tiny());
  s.wait(id);
  auto e = *s.get(id);
  EXPECT_EQ(e.status, "failed");
  EXPECT_NE(e.error.find("avae/simple-shapes/low: diverged"), std::string::npos) << e.error;
  for (const auto& st : s.stages(id)) {
    if (st.key == "avae/simple-shapes/low")
      EXPECT_EQ(st.status, "failed");
    else if (st.key.find("/avae/low/") != std::string::npos || st.kind == "report")
      EXPECT_EQ(st.status, "blocked") << st.key;
    else
      EXPECT_EQ(st.status, "done") << st.key;
  }
  // A fixed executor and a restart retry only what did not finish.
  s.runner().shutdown();
}

// The running stages share the cores evenly, anew whenever one starts or ends: a stage
// alone has all 6, two side by side 3 each, and a running stage's count follows (the
// kernels read ctx.threads_now at every call). A sampler watches the counts of the stages
// inside their executors: they never add up to more than the cores (before, a stage that
// started alone kept all of them and one beside it got one more), and some stage's count
// moved while it ran.
TEST(Runner, RunningStagesShareTheCoresAsTheyStartAndEnd) {
  test::TempDir dir("runner");
  auto o = test::fixture_options(dir.str(), 20);
  o.cores = 6;
  std::mutex mu;
  std::map<std::string, const std::atomic<int>*> running;  // stage key -> its cores now
  std::map<std::string, std::set<int>> seen;               // stage key -> counts seen
  int most_held = 0;
  auto sample = [&] {  // under mu
    int held = 0;
    for (const auto& [key, cores] : running) {
      const int n = cores->load();
      seen[key].insert(n);
      held += n;
    }
    most_held = std::max(most_held, held);
  };
  for (auto& [kind, executor] : *o.executors)
    executor = [&, inner = executor](StageContext& ctx) {
      ASSERT_NE(ctx.threads_now, nullptr) << ctx.key;
      EXPECT_EQ(ctx.threads, ctx.threads_now->load()) << ctx.key;
      {
        std::lock_guard lk(mu);
        running[ctx.key] = ctx.threads_now;
        sample();
      }
      inner(ctx);
      std::lock_guard lk(mu);
      sample();
      running.erase(ctx.key);
    };
  std::atomic<bool> done{false};
  std::thread sampler([&] {
    while (!done) {
      {
        std::lock_guard lk(mu);
        sample();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  ExperimentService s(o);
  const int64_t id = s.create(tiny());
  s.wait(id);
  done = true;
  sampler.join();
  EXPECT_EQ(s.get(id)->status, "done");
  bool alone = false, beside = false, moved = false;
  for (const auto& [key, counts] : seen) {
    EXPECT_GE(*counts.begin(), 1) << key;
    EXPECT_LE(*counts.rbegin(), 6) << key;
    alone |= counts.count(6) > 0;
    beside |= counts.count(3) > 0;
    moved |= counts.size() > 1;
  }
  EXPECT_TRUE(alone);
  EXPECT_TRUE(beside);
  EXPECT_TRUE(moved);
  EXPECT_LE(most_held, 6);
}

// The slots time-left estimates replay: stages beyond the cores share them, so they do not
// advance faster; with a launcher the cluster's queue decides (unknown: 0). Each
// experiment has its own: one whose executor block says local runs here beside one on the
// default launcher.
TEST(Runner, ParallelStagesAreTheCoresOrUnknownOnABatchQueue) {
  struct NeverLaunches final : StageLauncher {
    std::string name() const override { return "never"; }
    StageOutput run(StageContext&, const std::function<bool()>&, const JobStateSink&) override {
      throw std::logic_error("not launched in this test");
    }
  };
  test::TempDir dir("runner");
  auto o = test::fixture_options(dir.str());
  o.cores = 6;
  o.concurrency = 2;
  EXPECT_EQ(ExperimentService(o).parallel_stages_of({}), 2);
  o.cores = 2;
  o.concurrency = 256;
  EXPECT_EQ(ExperimentService(o).parallel_stages_of({}), 2);
  o.launcher = std::make_shared<NeverLaunches>();
  ExperimentService s(o);
  EXPECT_EQ(s.parallel_stages_of({}), 0);
  EXPECT_EQ(s.parallel_stages_of({{"kind", "local"}}), 2);
  const int64_t launched = s.create(tiny(), false);
  auto here = tiny();
  here["name"] = "here";
  here["executor"] = {{"kind", "local"}};
  const int64_t local = s.create(here, false);
  EXPECT_EQ(s.parallel_stages(launched), 0);
  EXPECT_EQ(s.parallel_stages(local), 2);
  EXPECT_EQ(s.store().experiment(local)->executor, R"({"kind":"local"})");
  // Started, the local one runs here to the end although the default launcher never runs.
  s.start(local);
  s.wait(local);
  EXPECT_EQ(s.get(local)->status, "done");
}

TEST(Runner, InvalidConfigIsRefusedBeforeAnythingIsStored) {
  test::TempDir dir("runner");
  ExperimentService s(test::fixture_options(dir.str()));
  auto bad = tiny();
  bad["regimes"] = {"full", "mid"};
  try {
    s.create(bad);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field, "config.regimes[1]");
  }
  EXPECT_TRUE(s.list().empty());
}

TEST(Runner, RemoveRefusesARunningExperiment) {
  test::TempDir dir("runner");
  ExperimentService s(test::fixture_options(dir.str(), 20));
  const int64_t id = s.create(tiny());
  EXPECT_THROW(s.remove(id), std::runtime_error);
  s.cancel(id);
  s.wait(id);
  s.remove(id);
  EXPECT_FALSE(s.get(id));
}
