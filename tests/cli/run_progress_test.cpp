// `gwrl run`'s progress line as a user reads it: a running stage shows its time left,
// estimated from a stage of its kind this data directory has already timed.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <string>

#include "common/run_binary.h"
#include "common/temp_dir.h"

namespace {

using gwrl::test::run_gwrl;

// A Simple Shapes experiment of one PPO policy on the attributes (a cheap stage, mostly
// one thread, whose length is set by its timesteps) and its evaluation.
std::string tiny_config(int timesteps) {
  return R"({"name": "progress", "seed": 0, "environments": {"simple-shapes": {
      "algorithms": ["ppo"], "dataset": {"size": 512, "held_out": 64},
      "ppo": {"timesteps": )" +
         std::to_string(timesteps) + R"(, "n_steps": 128, "epochs": 1}}},
    "regimes": ["full"], "representations": ["attr"], "seeds": 1, "eval_episodes": 1})";
}

TEST(CliRun, ProgressLineShowsARunningStagesTimeLeft) {
  gwrl::test::TempDir dir("cli_progress");
  const std::string data = dir.str() + "/data";
  // The first run times a 16k-step policy here.
  std::ofstream(dir.str() + "/first.json") << tiny_config(16384);
  const auto first = run_gwrl("run --config " + dir.str() + "/first.json --data " + data);
  ASSERT_EQ(first.code, 0) << first.out;
  // The second trains the same policy 32 times longer (a second or more; it starts at
  // once): the progress line, written when the run is half a second old (stderr is a pipe,
  // so a line every 10 s from then on), shows it running with the first one's time scaled
  // by the timesteps.
  std::ofstream(dir.str() + "/second.json") << tiny_config(32 * 16384);
  const auto second = run_gwrl("run --config " + dir.str() + "/second.json --data " + data);
  ASSERT_EQ(second.code, 0) << second.out;
  const std::regex running(R"(policy/simple-shapes/attr/\S+ \d+% \(\d+[hms][0-9hms]* left\))");
  EXPECT_TRUE(std::regex_search(second.out, running)) << second.out;
  // And the bar's time left for the experiment.
  EXPECT_TRUE(std::regex_search(second.out, std::regex(R"(eta >?\d+[hms])"))) << second.out;
}

}  // namespace
