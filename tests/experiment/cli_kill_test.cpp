// `gwrl run` as a user runs it: an invalid config is refused naming the field; the
// `smoke` experiment killed with SIGKILL mid-run and started again with the same command
// finishes without redoing finished stages, and its results equal an uninterrupted run.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include "common/result_row.h"
#include "stage_fixtures.h"
#include "store/run_store.h"

using namespace gwrl;

namespace {

struct Output {
  int code;
  std::string text;
};

Output run_gwrl(const std::string& args) {
  const std::string cmd = std::string(GWRL_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

pid_t spawn_gwrl(const std::vector<std::string>& args, const std::string& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    FILE* f = std::freopen(log.c_str(), "w", stderr);
    (void)f;
    std::vector<char*> argv;
    std::string bin = GWRL_BINARY;
    argv.push_back(bin.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(GWRL_BINARY, argv.data());
    _exit(127);
  }
  return pid;
}

std::map<std::string, double> results_of(const std::string& data) {
  store::RunStore s(data + "/gwrl.db");
  return test::returns_by_row(s.results(s.experiments().at(0).id));
}

}  // namespace

TEST(CliRun, InvalidConfigNamesTheFieldAndRunsNothing) {
  test::TempDir dir("cli");
  const std::string config = dir.str() + "/bad.json";
  std::ofstream(config) << R"({"environments": ["simple-shapes"], "regimes": ["full", "mid"]})";
  auto r = run_gwrl("run --config " + config + " --data " + dir.str() + "/data");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.text.find("config.regimes[1]: must be one of full, low (got \"mid\")"),
            std::string::npos)
      << r.text;
  EXPECT_FALSE(std::filesystem::exists(dir.str() + "/data/gwrl.db"));
}

TEST(CliRun, KillNineAndRestartFinishesTheSmokeExperiment) {
  test::TempDir dir("cli");
  const std::string data = dir.str() + "/data";
  const std::vector<std::string> args = {"run", "--preset", "smoke",         "--data",
                                         data,  "--quiet",  "--concurrency", "2"};
  const pid_t pid = spawn_gwrl(args, dir.str() + "/first.log");
  ASSERT_GT(pid, 0);
  // Wait until some stages are done and others are running, then kill -9.
  std::map<std::string, double> done_before;
  bool killed = false;
  for (int i = 0; i < 6000 && !killed; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (!std::filesystem::exists(data + "/gwrl.db")) continue;
    try {
      store::RunStore s(data + "/gwrl.db");
      auto exps = s.experiments();
      if (exps.empty()) continue;
      int done = 0, running = 0;
      for (const auto& st : s.stages(exps[0].id)) {
        done += st.status == "done";
        running += st.status == "running";
      }
      if (done >= 4 && running >= 1) {
        kill(pid, SIGKILL);
        killed = true;
        for (const auto& st : s.stages(exps[0].id))
          if (st.status == "done") done_before[st.key] = st.finished_at;
      }
    } catch (const std::exception&) {
      // the schema may be half created at the very start
    }
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(killed) << "the run ended before it could be killed";
  ASSERT_TRUE(WIFSIGNALED(status));

  // The same command again resumes it.
  std::string cmd;
  for (const auto& a : args) cmd += a + " ";
  auto second = run_gwrl(cmd);
  ASSERT_EQ(second.code, 0) << second.text;
  EXPECT_NE(second.text.find("(resumed)"), std::string::npos) << second.text;

  store::RunStore s(data + "/gwrl.db");
  ASSERT_EQ(s.experiments().size(), 1u);
  const auto e = s.experiments()[0];
  EXPECT_EQ(e.status, "done");
  EXPECT_EQ(e.owner_pid, 0);
  for (const auto& st : s.stages(e.id)) {
    EXPECT_EQ(st.status, "done") << st.key;
    const auto runs = s.stage_runs(st.id);
    int completed = 0;
    for (const auto& r : runs) completed += r.outcome == "done";
    EXPECT_EQ(completed, 1) << st.key;
    if (done_before.count(st.key)) {
      EXPECT_EQ(runs.size(), 1u) << st.key << " ran again";
      EXPECT_DOUBLE_EQ(st.finished_at, done_before[st.key]);
    }
  }
  EXPECT_FALSE(s.results(e.id).empty());

  // An uninterrupted run in a fresh directory gives the same results.
  const std::string clean = dir.str() + "/clean";
  auto third = run_gwrl("run --preset smoke --data " + clean + " --quiet --concurrency 2");
  ASSERT_EQ(third.code, 0) << third.text;
  EXPECT_EQ(results_of(data), results_of(clean));
}
