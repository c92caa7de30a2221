// `gwrl train policy`, `gwrl eval` and `gwrl bench rl` as a user runs them.
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "common/run_binary.h"
#include "common/temp_dir.h"

namespace {

using gwrl::test::run_gwrl;

class RlCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(GWRL_BINARY)) GTEST_SKIP() << "gwrl not built";
    temp_ = std::make_unique<gwrl::test::TempDir>("rl_cli");
    dir_ = temp_->str();
  }
  std::unique_ptr<gwrl::test::TempDir> temp_;
  std::string dir_;
};

TEST_F(RlCli, TrainThenEvaluateOnSimpleShapes) {
  const std::string ckpt = dir_ + "/p.ckpt";
  auto t =
      run_gwrl("train policy --obs attr --timesteps 8192 --seed 1 --quiet --json --out " + ckpt);
  ASSERT_EQ(t.code, 0) << t.out;
  EXPECT_NE(t.out.find("\"timesteps\": 8192"), std::string::npos) << t.out;
  auto e = run_gwrl("eval --policy " + ckpt + "," + ckpt + " --episodes 20 --json");
  ASSERT_EQ(e.code, 0) << e.out;
  EXPECT_NE(e.out.find("\"normalised_mean\""), std::string::npos) << e.out;
  EXPECT_NE(e.out.find("\"random_mean_return\""), std::string::npos);
  // A unimodal policy cannot be evaluated on another representation.
  auto bad = run_gwrl("eval --policy " + ckpt + " --obs gw_v --episodes 5");
  EXPECT_EQ(bad.code, 2) << bad.out;
}

// Every setting of rl's table is a flag of its own, read over the preset and --set.
TEST_F(RlCli, SettingFlagsOverThePreset) {
  auto r = run_gwrl(
      "train policy --obs attr --preset ppo --set gamma=0.5,pi_hidden=32,32 --lr 1e-3 "
      "--optimizer rmsprop --ortho_init false --n_envs 4 --print-config",
      false);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["gamma"], 0.5);
  EXPECT_EQ(j["lr"], 1e-3);
  EXPECT_EQ(j["optimizer"], "rmsprop");
  EXPECT_EQ(j["ortho_init"], false);
  EXPECT_EQ(j["pi_hidden"], nlohmann::json({32, 32}));
  EXPECT_EQ(j["n_envs"], 4);
  EXPECT_EQ(j["n_steps"], 2048);  // the preset's
  auto help = run_gwrl("train policy --help");
  EXPECT_NE(help.out.find("--gae_lambda"), std::string::npos) << help.out;
}

TEST_F(RlCli, BadFlagsAndConfigFieldsAreUsageErrors) {
  auto r = run_gwrl("train policy --obs attr --set gama=0.9 --timesteps 10");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("--set.gama: unknown field"), std::string::npos) << r.out;
  auto f = run_gwrl("train policy --obs attr --gamma 1.5 --timesteps 10");
  EXPECT_EQ(f.code, 2);
  EXPECT_NE(f.out.find("--gamma: must be in [0, 1] (got 1.5)"), std::string::npos) << f.out;
  // The run's length under the policy stages' name, `timesteps`, with its range.
  auto t = run_gwrl("train policy --obs attr --timesteps 0");
  EXPECT_EQ(t.code, 2);
  EXPECT_NE(t.out.find("--timesteps: must be in [1, "), std::string::npos) << t.out;
  EXPECT_EQ(run_gwrl("train policy --obs attr --steps 10").code, 2);  // not a flag of this command
  auto a = run_gwrl("train policy --algo dqn");
  EXPECT_EQ(a.code, 2) << a.out;
  auto o = run_gwrl("train policy --obs nope --timesteps 10");
  EXPECT_NE(o.code, 0);
  EXPECT_NE(o.out.find("unknown observation representation 'nope'"), std::string::npos) << o.out;
}

TEST_F(RlCli, BenchReportsStepsPerSecond) {
  auto r = run_gwrl("bench rl --obs attr --steps 4096 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("\"attr_steps_per_s\""), std::string::npos) << r.out;
}

// Both ways of providing images give the same returns in every condition of the block.
TEST_F(RlCli, BenchEvalTimesEveryConditionBothWays) {
  auto r = run_gwrl("bench eval --env simple-shapes --train v --episodes 2 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["conditions"].size(), 11u) << r.out;  // standard's block on a multimodal policy
  for (const auto& [label, c] : j["conditions"].items()) {
    EXPECT_TRUE(c["same_returns"].get<bool>()) << label;
    EXPECT_GT(c["on_demand_steps_per_s"].get<double>(), 0) << label;
  }
  EXPECT_GT(j["every_step_seconds"].get<double>(), 0);
}

}  // namespace
