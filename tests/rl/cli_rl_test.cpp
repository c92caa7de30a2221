// `gwrl train policy`, `gwrl eval` and `gwrl bench rl` as a user runs them.
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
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
  auto t = run_gwrl("train policy --obs attr --steps 8192 --seed 1 --quiet --json --out " + ckpt);
  ASSERT_EQ(t.code, 0) << t.out;
  EXPECT_NE(t.out.find("\"steps\": 8192"), std::string::npos) << t.out;
  auto e = run_gwrl("eval --policy " + ckpt + "," + ckpt + " --episodes 20 --json");
  ASSERT_EQ(e.code, 0) << e.out;
  EXPECT_NE(e.out.find("\"normalised_mean\""), std::string::npos) << e.out;
  EXPECT_NE(e.out.find("\"random_mean_return\""), std::string::npos);
  // A unimodal policy cannot be evaluated on another representation.
  auto bad = run_gwrl("eval --policy " + ckpt + " --obs gw_v --episodes 5");
  EXPECT_EQ(bad.code, 2) << bad.out;
}

TEST_F(RlCli, BadFlagsAndConfigFieldsAreUsageErrors) {
  auto r = run_gwrl("train policy --obs attr --set gama=0.9 --steps 10");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("'gama'"), std::string::npos) << r.out;
  auto a = run_gwrl("train policy --algo dqn");
  EXPECT_EQ(a.code, 2) << a.out;
  auto o = run_gwrl("train policy --obs nope --steps 10");
  EXPECT_NE(o.code, 0);
  EXPECT_NE(o.out.find("unknown observation representation 'nope'"), std::string::npos) << o.out;
}

TEST_F(RlCli, BenchReportsStepsPerSecond) {
  auto r = run_gwrl("bench rl --obs attr --steps 4096 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("\"attr_steps_per_s\""), std::string::npos) << r.out;
}

}  // namespace
