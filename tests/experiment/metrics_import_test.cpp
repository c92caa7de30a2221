// A batch job's metric points reach the run store exactly once (experiment/metrics_import.h):
// a controller that dies after the store committed a batch but before it wrote the offset
// file replays those lines on restart, and the replay adds nothing; a line still being
// written waits for its newline; the offset file never runs ahead of the store.
#include "experiment/metrics_import.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/temp_dir.h"
#include "store/run_store.h"

namespace fs = std::filesystem;
using namespace gwrl;
using namespace gwrl::experiment;

namespace {

struct Fixture : test::TempDir {
  Fixture() : TempDir("metrics_import") { fs::create_directories(jd()); }
  fs::path jd() const { return path / "stage.partial" / ".job"; }
  void append(const std::string& text) {
    std::ofstream(jd() / "metrics.jsonl", std::ios::app) << text;
  }
  static std::string point(int64_t step, const std::string& name, double v) {
    return "{\"step\":" + std::to_string(step) + ",\"name\":\"" + name +
           "\",\"value\":" + std::to_string(v) + "}\n";
  }
};

int64_t make_stage(store::RunStore& s) {
  store::ExperimentRecord e;
  e.name = "t";
  e.config = "{}";
  e.config_hash = "h";
  store::StageRecord st;
  st.key = "policy/x";
  st.kind = "policy";
  st.hash = "ab";
  st.config = "{}";
  st.deps = "{}";
  const int64_t id = s.create_experiment(e, {st});
  return s.stages(id).at(0).id;
}

// What a controller that takes the stage over does (runner.cpp, for launched stages).
MetricsImporter importer(store::RunStore& s, int64_t stage, const fs::path& jd) {
  return MetricsImporter(jd, once_per_point(s.metric_keys(stage), s.metrics_sink(stage)),
                         [&s] { s.flush_metrics(); });
}

}  // namespace

TEST(MetricsImport, ReplayAfterARestartAddsNothing) {
  Fixture f;
  store::RunStore s((f.path / "gwrl.db").string());
  const int64_t stage = make_stage(s);
  f.append(Fixture::point(256, "loss", 1.5) + Fixture::point(256, "ep_rew_mean", -3) +
           Fixture::point(512, "loss", 1.25));
  importer(s, stage, f.jd()).import();
  EXPECT_EQ(s.metrics(stage).size(), 3u);
  // The controller died after the commit, before the offset file: the restart replays all.
  fs::remove(f.jd() / "imported");
  f.append(Fixture::point(768, "loss", 1.0) + "{\"step\":1024,\"na");  // the last line is half
  auto second = importer(s, stage, f.jd());
  second.import();
  const auto points = s.metrics(stage);
  ASSERT_EQ(points.size(), 4u);
  EXPECT_EQ(points.back().step, 768);
  EXPECT_DOUBLE_EQ(points.back().value, 1.0);
  f.append("me\":\"loss\",\"value\":0.5}\n");  // the line completes
  second.import();
  EXPECT_EQ(s.metrics(stage).size(), 5u);
  // The offset file says all of it, and only after the store had it.
  std::ifstream in(f.jd() / "imported");
  int64_t offset = 0;
  in >> offset;
  EXPECT_EQ(offset, int64_t(fs::file_size(f.jd() / "metrics.jsonl")));
}

// A requeued job that resumed from a checkpoint logs its last steps again: one point each.
TEST(MetricsImport, ARequeuedJobsRepeatedStepsAreKeptOnce) {
  Fixture f;
  store::RunStore s((f.path / "gwrl.db").string());
  const int64_t stage = make_stage(s);
  f.append(Fixture::point(1, "loss", 2) + Fixture::point(2, "loss", 1.9));
  importer(s, stage, f.jd()).import();
  f.append(Fixture::point(2, "loss", 1.9) + Fixture::point(3, "loss", 1.8));
  importer(s, stage, f.jd()).import();  // a new controller: the store holds steps 1 and 2
  const auto points = s.metrics(stage);
  ASSERT_EQ(points.size(), 3u);
  EXPECT_EQ(points[2].step, 3);
}

// A store that cannot commit keeps the offset file behind the points it was given.
TEST(MetricsImport, OffsetWaitsForTheStore) {
  Fixture f;
  int64_t got = 0;
  bool store_ok = false;
  MetricsImporter imp(
      f.jd(), [&](int64_t, std::string_view, double) { ++got; },
      [&] {
        if (!store_ok) throw std::runtime_error("database is locked");
      });
  f.append(Fixture::point(1, "loss", 2));
  imp.import();
  EXPECT_EQ(got, 1);
  EXPECT_FALSE(fs::exists(f.jd() / "imported"));
  store_ok = true;
  imp.import();  // nothing new, but the offset is written now
  EXPECT_EQ(got, 1);
  EXPECT_TRUE(fs::exists(f.jd() / "imported"));
}
