// `gwrl train policy`, `gwrl eval` and `gwrl bench rl` as a user runs them.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

namespace {

struct Result {
  int code;
  std::string out;
};

Result run(const std::string& args) {
  const std::string cmd = std::string(GWRL_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

class RlCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(GWRL_BINARY)) GTEST_SKIP() << "gwrl not built";
    dir_ = ::testing::TempDir() + "/gwrl_rl_cli";
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string dir_;
};

TEST_F(RlCli, TrainThenEvaluateOnSimpleShapes) {
  const std::string ckpt = dir_ + "/p.ckpt";
  auto t = run("train policy --obs attr --steps 8192 --seed 1 --quiet --json --out " + ckpt);
  ASSERT_EQ(t.code, 0) << t.out;
  EXPECT_NE(t.out.find("\"steps\": 8192"), std::string::npos) << t.out;
  auto e = run("eval --policy " + ckpt + "," + ckpt + " --episodes 20 --json");
  ASSERT_EQ(e.code, 0) << e.out;
  EXPECT_NE(e.out.find("\"normalised_mean\""), std::string::npos) << e.out;
  EXPECT_NE(e.out.find("\"random_mean_return\""), std::string::npos);
  // A unimodal policy cannot be evaluated on another representation.
  auto bad = run("eval --policy " + ckpt + " --obs gw_v --episodes 5");
  EXPECT_EQ(bad.code, 2) << bad.out;
}

TEST_F(RlCli, BadFlagsAndConfigFieldsAreUsageErrors) {
  auto r = run("train policy --obs attr --set gama=0.9 --steps 10");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("'gama'"), std::string::npos) << r.out;
  auto a = run("train policy --algo dqn");
  EXPECT_EQ(a.code, 2) << a.out;
  auto o = run("train policy --obs nope --steps 10");
  EXPECT_NE(o.code, 0);
  EXPECT_NE(o.out.find("unknown observation representation 'nope'"), std::string::npos) << o.out;
}

TEST_F(RlCli, BenchReportsStepsPerSecond) {
  auto r = run("bench rl --obs attr --steps 4096 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("\"attr_steps_per_s\""), std::string::npos) << r.out;
}

}  // namespace
