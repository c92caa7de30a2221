// Time-left estimates: measured costs by the most specific match (scaled by budget), the
// progress rate of running stages, and the schedule replay over dependencies and slots.
#include "experiment/time_left.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace gwrl::experiment {
namespace {

using nlohmann::json;

store::StageRecord stage(int64_t id, const std::string& key, const std::string& kind,
                         const json& config, const std::string& status,
                         json deps = json::object()) {
  store::StageRecord s;
  s.id = id;
  s.key = key;
  s.kind = kind;
  s.hash = "h" + std::to_string(id);
  s.config = config.dump();
  s.deps = deps.dump();
  s.status = status;
  return s;
}

store::StageRecord finished(int64_t id, const std::string& kind, const json& config,
                            double seconds) {
  auto s = stage(id, kind + "/" + std::to_string(id), kind, config, "done");
  s.started_at = 1000;
  s.finished_at = 1000 + seconds;
  return s;
}

TEST(StageCosts, MostSpecificMatchFirstAndScaledByBudget) {
  StageCosts costs;
  costs.add(finished(1, "policy",
                     {{"env", "ss"}, {"representation", "v"}, {"timesteps", 1000}, {"seed", 0}},
                     100));
  costs.add(finished(2, "policy",
                     {{"env", "ss"}, {"representation", "attr"}, {"timesteps", 1000}, {"seed", 0}},
                     10));
  auto cached =
      finished(3, "policy", {{"env", "ss"}, {"representation", "attr"}, {"timesteps", 1000}}, 1);
  cached.cached = true;  // a reuse took no work: not a measurement
  costs.add(cached);
  EXPECT_EQ(costs.size(), 2u);
  // Same config but the seed: the measurement itself.
  auto s =
      stage(9, "p", "policy",
            {{"env", "ss"}, {"representation", "v"}, {"timesteps", 1000}, {"seed", 4}}, "pending");
  EXPECT_DOUBLE_EQ(*costs.estimate(s), 100);
  // Same representation, twice the budget: twice the time.
  s.config =
      json{{"env", "ss"}, {"representation", "attr"}, {"timesteps", 2000}, {"seed", 1}}.dump();
  EXPECT_DOUBLE_EQ(*costs.estimate(s), 20);
  // Only the kind and environment match: the median of both, scaled.
  s.config = json{{"env", "ss"}, {"representation", "gw"}, {"timesteps", 500}}.dump();
  EXPECT_DOUBLE_EQ(*costs.estimate(s), 0.5 * 55);
  // Nothing of the kind ran here.
  EXPECT_FALSE(costs.estimate(stage(10, "v", "vae", {{"env", "ss"}}, "pending")).has_value());
  // Its output is already in the store: it will be reused at once.
  EXPECT_DOUBLE_EQ(*costs.estimate(stage(1, "x", "gw", json::object(), "pending")), 0);
}

TEST(StageTimeLeft, RunningStagesBlendRateAndMeasurement) {
  StageCosts none;
  auto s = stage(1, "vae/ss", "vae", {{"env", "ss"}}, "running");
  s.started_at = 100;
  s.progress = 0.25;
  EXPECT_DOUBLE_EQ(*stage_time_left(s, none, 140).seconds, 120);  // 40 s for a quarter
  s.progress = 0.0;
  EXPECT_FALSE(stage_time_left(s, none, 140).seconds.has_value());  // no rate, no measurement
  StageCosts costs;
  costs.add(finished(7, "vae", {{"env", "ss"}}, 200));
  EXPECT_DOUBLE_EQ(*stage_time_left(s, costs, 140).seconds, 160);  // measured 200, 40 spent
  s.progress = 0.5;  // rate says 40 more, the measurement 160: weighted by the progress
  EXPECT_DOUBLE_EQ(*stage_time_left(s, costs, 140).seconds, 0.5 * 40 + 0.5 * 160);
  EXPECT_DOUBLE_EQ(*stage_time_left(finished(8, "vae", {}, 5), costs, 140).seconds, 0);
}

TEST(ExperimentTimeLeft, ReplaysTheScheduleOverSlots) {
  StageCosts costs;
  costs.add(finished(100, "policy", {{"env", "ss"}}, 60));
  costs.add(finished(101, "eval", {{"env", "ss"}}, 10));
  auto gw = stage(1, "gw/ss", "gw", {{"env", "ss"}}, "running");
  gw.started_at = 0;
  gw.progress = 0.5;  // 30 s more
  std::vector<store::StageRecord> stages = {gw};
  for (int i = 0; i < 2; ++i) {
    const std::string p = "policy/s" + std::to_string(i);
    stages.push_back(
        stage(2 + i, p, "policy", {{"env", "ss"}, {"seed", i}}, "pending", {{"model", "gw/ss"}}));
    stages.push_back(stage(4 + i, "eval/s" + std::to_string(i), "eval", {{"env", "ss"}}, "pending",
                           {{"policy", p}}));
  }
  // One slot: 30 + (60 + 10) * 2. Two slots: the policies run side by side: 30 + 60 + 10.
  auto one = experiment_time_left(stages, costs, 1, 30);
  EXPECT_DOUBLE_EQ(one.seconds, 170);
  EXPECT_EQ(one.unknown, 0);
  EXPECT_DOUBLE_EQ(experiment_time_left(stages, costs, 2, 30).seconds, 100);
  EXPECT_EQ(one.stages.size(), 5u);
  EXPECT_FALSE(one.queue_bound);
  // Slots unknown (a batch queue): every ready stage at once, the critical path, a floor.
  const auto queued = experiment_time_left(stages, costs, 0, 30);
  EXPECT_TRUE(queued.queue_bound);
  EXPECT_DOUBLE_EQ(queued.seconds, 100);
  // A stage of a kind never timed here makes the total a floor.
  stages.push_back(stage(9, "report", "report", json::object(), "pending", {{"e0", "eval/s0"}}));
  const auto floor = experiment_time_left(stages, costs, 2, 30);
  EXPECT_EQ(floor.unknown, 1);
  EXPECT_DOUBLE_EQ(floor.seconds, 100);
  // Finished, failed and blocked stages take no time.
  for (auto& s : stages) s.status = s.kind == "eval" ? "blocked" : "done";
  EXPECT_DOUBLE_EQ(experiment_time_left(stages, costs, 2, 30).seconds, 0);
}

// The replay starts ready stages as the runner picks them: the highest priority first
// (eval > policy > vae > dataset), then the first listed; a stage whose input failed never
// starts. Two slots, so the order shows in the total.
TEST(ExperimentTimeLeft, StartsStagesInTheRunnersOrder) {
  StageCosts costs;  // every kind: 1 s per step
  for (const std::string kind : {"dataset", "vae", "policy", "eval"})
    costs.add(finished(100 + kind.size(), kind, {{"env", "ss"}, {"steps", 1}}, 1));
  auto pending = [](int64_t id, const std::string& kind, int steps, json deps = json::object()) {
    return stage(id, kind + "/" + std::to_string(id), kind, {{"env", "ss"}, {"steps", steps}},
                 "pending", deps);
  };
  // Listed first but of the lowest priority, the long dataset stage starts last: 1 + 100.
  std::vector<store::StageRecord> by_priority = {pending(1, "dataset", 100), pending(2, "vae", 1),
                                                 pending(3, "policy", 1)};
  EXPECT_DOUBLE_EQ(experiment_time_left(by_priority, costs, 2, 0).seconds, 101);
  // Equal priorities: the first listed first, so the long one listed last waits: 1 + 100.
  std::vector<store::StageRecord> by_order = {pending(1, "vae", 1), pending(2, "vae", 1),
                                              pending(3, "vae", 100)};
  EXPECT_DOUBLE_EQ(experiment_time_left(by_order, costs, 2, 0).seconds, 101);
  by_order = {pending(3, "vae", 100), pending(1, "vae", 1), pending(2, "vae", 1)};
  EXPECT_DOUBLE_EQ(experiment_time_left(by_order, costs, 2, 0).seconds, 100);
  // A dependent becomes ready when its last input ends; one of a failed input never runs.
  auto failed = stage(4, "vae/4", "vae", {{"env", "ss"}, {"steps", 1}}, "failed");
  std::vector<store::StageRecord> chain = {
      pending(1, "vae", 10),
      pending(2, "vae", 20),
      failed,
      pending(5, "policy", 5, {{"a", "vae/1"}, {"b", "vae/2"}}),
      pending(6, "eval", 1000, {{"policy", "policy/5"}, {"other", "vae/4"}}),
      pending(7, "eval", 3, {{"policy", "policy/5"}})};
  const auto left = experiment_time_left(chain, costs, 2, 0);
  EXPECT_DOUBLE_EQ(left.seconds, 28);  // max(10, 20), then 5, then 3
  EXPECT_EQ(left.stages.size(), 5u);   // the one that never runs still has its estimate
}

}  // namespace
}  // namespace gwrl::experiment
