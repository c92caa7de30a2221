// Crash recovery: a process running a tiny experiment is killed with SIGKILL mid-run;
// a new process resumes it. No finished stage runs again, interrupted training stages
// continue from their checkpoints, the store is consistent, and the results equal those
// of an uninterrupted run.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <map>

#include "common/result_row.h"
#include "experiment/service.h"
#include "stage_fixtures.h"

using namespace gwrl;
using namespace gwrl::experiment;
using nlohmann::json;

namespace {

json tiny() {
  return json::parse(R"({
    "name": "tiny",
    "environments": {"simple-shapes": {"algorithms": ["ppo"], "dataset": {"size": 128, "held_out": 16}}},
    "regimes": ["full", "low"],
    "representations": ["attr", "gw", "avae"],
    "train_modalities": ["attr", "v"],
    "seeds": 1,
    "eval_episodes": 2
  })");
}

std::map<std::string, double> result_map(ExperimentService& s, int64_t id) {
  return test::returns_by_row(s.results(id), &store::ResultRow::normalised_return);
}

}  // namespace

TEST(CrashRecovery, KillNineThenResume) {
  test::TempDir dir("crash");
  int64_t id;
  {
    ExperimentService s(test::fixture_options(dir.str(), 30));
    id = s.create(tiny(), /*start=*/false);
  }
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ExperimentService s(test::fixture_options(dir.str(), 30));
    s.start(id);
    s.wait(id);
    _exit(0);
  }
  // Kill it once some stages are done and a training stage is part-way.
  std::map<std::string, double> done_before;  // key -> finished_at
  std::set<std::string> running_at_kill;
  {
    store::RunStore watch((std::filesystem::path(dir.str()) / "gwrl.db").string());
    bool ready = false;
    for (int i = 0; i < 3000 && !ready; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      int done = 0;
      bool partial = false;
      for (const auto& st : watch.stages(id)) {
        done += st.status == "done";
        partial |=
            st.status == "running" && st.progress > 0 && st.progress < 0.7 && st.kind == "policy";
      }
      ready = done >= 8 && partial;
    }
    ASSERT_TRUE(ready) << "the child never reached the middle of the run";
    ASSERT_EQ(kill(child, SIGKILL), 0);
    int status = 0;
    waitpid(child, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status));
    for (const auto& st : watch.stages(id)) {
      if (st.status == "done") done_before[st.key] = st.finished_at;
      if (st.status == "running") running_at_kill.insert(st.key);
    }
    ASSERT_FALSE(running_at_kill.empty());
    EXPECT_EQ(watch.experiment(id)->status, "running");  // as the dead process left it
  }

  ExperimentService s(test::fixture_options(dir.str(), 1));
  s.start(id);
  s.wait(id);
  ASSERT_EQ(s.get(id)->status, "done") << s.get(id)->error;
  int resumed_from_checkpoint = 0;
  for (const auto& st : s.stages(id)) {
    const auto runs = s.store().stage_runs(st.id);
    if (done_before.count(st.key)) {
      EXPECT_EQ(runs.size(), 1u) << st.key << " ran again after the crash";
      EXPECT_DOUBLE_EQ(st.finished_at, done_before[st.key]) << st.key;
    } else if (running_at_kill.count(st.key)) {
      ASSERT_EQ(runs.size(), 2u) << st.key;
      EXPECT_EQ(runs[0].outcome, "interrupted");
      EXPECT_EQ(runs[1].outcome, "done");
      if (st.kind == "policy") {
        // 10 steps in all: the second run started from the checkpoint, not from zero.
        EXPECT_LT(s.metrics(st.id).size(), 20u);
        resumed_from_checkpoint += s.metrics(st.id).size() < 20;
      }
    } else {
      EXPECT_EQ(runs.size(), 1u) << st.key;
    }
    EXPECT_EQ(st.status, "done");
  }
  EXPECT_GE(resumed_from_checkpoint, 1);
  // No stray partial directories.
  for (const auto& e :
       std::filesystem::directory_iterator(std::filesystem::path(dir.str()) / "cache"))
    EXPECT_EQ(e.path().string().find(".partial"), std::string::npos) << e.path();

  // The results equal those of an uninterrupted run in a fresh data directory.
  test::TempDir clean("crash_clean");
  ExperimentService c(test::fixture_options(clean.str(), 1));
  const int64_t cid = c.create(tiny());
  c.wait(cid);
  ASSERT_EQ(c.get(cid)->status, "done");
  EXPECT_EQ(result_map(s, id), result_map(c, cid));
  EXPECT_EQ(result_map(s, id).size(), 17u);
}
