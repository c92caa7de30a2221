// Stage-cache garbage collection: after an experiment is removed, exactly the outputs no
// other experiment refers to are deleted (with their cache rows), a dry run deletes
// nothing, unreferenced checkpoint directories go too, and a running experiment blocks it.
#include "experiment/cache_gc.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "experiment/service.h"
#include "stage_fixtures.h"

using namespace gwrl;
using namespace gwrl::experiment;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

json tiny(int timesteps) {
  json j = json::parse(R"({
    "name": "tiny",
    "environments": {"simple-shapes": {"algorithms": ["ppo"], "dataset": {"size": 128, "held_out": 16}}},
    "regimes": ["full"],
    "representations": ["attr", "gw"],
    "train_modalities": ["attr", "v"],
    "seeds": 1,
    "eval_episodes": 2
  })");
  j["environments"]["simple-shapes"]["ppo"]["timesteps"] = timesteps;
  return j;
}

std::set<std::string> dirs_of(ExperimentService& s, int64_t id) {
  std::set<std::string> out;
  for (const auto& st : s.stages(id)) out.insert(st.dir);
  return out;
}

}  // namespace

TEST(CacheGc, RemovesOnlyWhatNoExperimentRefersTo) {
  test::TempDir dir("cache_gc");
  ExperimentService s(test::fixture_options(dir.str()));
  const int64_t a = s.create(tiny(1000));
  s.wait(a);
  const int64_t b = s.create(tiny(2000));  // shares the dataset, VAE, GW and random stages
  s.wait(b);
  ASSERT_EQ(s.get(a)->status, "done");
  ASSERT_EQ(s.get(b)->status, "done");
  const auto only_a = [&] {
    std::set<std::string> d = dirs_of(s, a);
    for (const auto& x : dirs_of(s, b)) d.erase(x);
    return d;
  }();
  ASSERT_FALSE(only_a.empty());
  // A stray checkpoint directory of a stage no experiment has.
  fs::create_directories(fs::path(dir.str()) / "cache" / "policy-0123456789abcdef0123.partial");

  EXPECT_EQ(collect_garbage(s, dir.str(), false).removed.size(),
            1u);  // only the stray one: a still refers
  s.remove(a);
  const GcReport dry = collect_garbage(s, dir.str(), true);
  EXPECT_EQ(std::set<std::string>(dry.removed.begin(), dry.removed.end()), only_a);
  EXPECT_GT(dry.bytes, 0);
  for (const auto& d : only_a) EXPECT_TRUE(fs::exists(fs::path(dir.str()) / d)) << d;  // dry run

  const GcReport done = collect_garbage(s, dir.str(), false);
  EXPECT_EQ(done.removed, dry.removed);
  EXPECT_EQ(done.kept, int(dirs_of(s, b).size()));
  for (const auto& d : only_a) EXPECT_FALSE(fs::exists(fs::path(dir.str()) / d)) << d;
  for (const auto& d : dirs_of(s, b))
    EXPECT_TRUE(fs::exists(fs::path(dir.str()) / d / "manifest.json")) << d;
  for (const auto& c : s.store().cache_entries()) EXPECT_FALSE(only_a.count(c.dir)) << c.dir;
  EXPECT_TRUE(collect_garbage(s, dir.str(), false).removed.empty());

  // a's config again: the shared stages are still cached, a's own ones run again.
  const int64_t again = s.create(tiny(1000));
  s.wait(again);
  ASSERT_EQ(s.get(again)->status, "done");
  int ran = 0;
  for (const auto& st : s.stages(again)) ran += !s.store().stage_runs(st.id).empty();
  EXPECT_EQ(ran, int(only_a.size()));
}

TEST(CacheGc, RefusesWhileAnExperimentRuns) {
  test::TempDir dir("cache_gc");
  ExperimentService s(test::fixture_options(dir.str(), 30));
  const int64_t id = s.create(tiny(1000));
  EXPECT_THROW(collect_garbage(s, dir.str(), true), std::runtime_error);
  s.cancel(id);
  s.wait(id);
  EXPECT_NO_THROW(collect_garbage(s, dir.str(), true));
}
