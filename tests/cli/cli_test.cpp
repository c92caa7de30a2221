// Runs the built gwrl binary as a user would.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "common/run_binary.h"
#include "common/temp_dir.h"

namespace {

using gwrl::test::run_gwrl;

TEST(Cli, HelpAndVersion) {
  auto h = run_gwrl("--help");
  EXPECT_EQ(h.code, 0);
  EXPECT_NE(h.out.find("usage: gwrl"), std::string::npos);
  auto v = run_gwrl("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_EQ(v.out.rfind("gwrl ", 0), 0u);
}

TEST(Cli, UnknownCommandIsOneLineAndExit2) {
  auto r = run_gwrl("frobnicate");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("unknown command 'frobnicate'"), std::string::npos);
  EXPECT_EQ(r.out.find('\n'), r.out.size() - 1);
}

// `gwrl run --print-config` shows a preset resolved: the table defaults it leaves out
// filled in, its overrides over them; nothing runs.
TEST(Cli, RunPrintsTheResolvedConfig) {
  auto r = run_gwrl("run --preset standard --print-config", false);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  const auto& factory = j["environments"]["factory"];
  EXPECT_EQ(factory["vae"]["width"], 64);       // standard's
  EXPECT_EQ(factory["vae"]["batch_size"], 32);  // the table's Factory default
  EXPECT_EQ(factory["ppo"]["n_steps"], 4096);   // the authors' PPO
  EXPECT_EQ(factory["ppo"]["lr"], 1e-3);        // standard's, for Factory
  EXPECT_EQ(j["environments"]["simple-shapes"]["ppo"]["lr"], 3e-4);
  EXPECT_EQ(run_gwrl("run --preset nope --print-config").code, 2);
}

// `gwrl train vae|gw|avae` take one flag per setting of the stage's table; a value the
// table or the model refuses is a usage error naming the flag (before any data is read).
TEST(Cli, TrainFlagsAreTheStageSettings) {
  gwrl::test::TempDir tmp("train_flags");
  const std::string common = " --env simple-shapes --data " + tmp.str() + " --out " + tmp.str();
  auto w = run_gwrl("train vae" + common + " --width 2");
  EXPECT_EQ(w.code, 2);
  EXPECT_NE(w.out.find("--width: must be in [4, 4096] (got 2)"), std::string::npos) << w.out;
  auto m = run_gwrl("train vae" + common + " --width 12");
  EXPECT_EQ(m.code, 2);
  EXPECT_NE(m.out.find("--width: must be a multiple of 8 (got 12)"), std::string::npos) << m.out;
  auto c = run_gwrl("train gw" + common + " --vae " + tmp.str() + " --cosine_lr 3");
  EXPECT_EQ(c.code, 2);
  EXPECT_NE(c.out.find("--cosine_lr: must be in [0, 1] (got 3)"), std::string::npos) << c.out;
  auto h = run_gwrl("train avae --help");
  EXPECT_NE(h.out.find("--lambda"), std::string::npos) << h.out;
  // The flags' help is the table's, with the range (cli/setting_flags.h).
  auto v = run_gwrl("train vae --help");
  EXPECT_NE(v.out.find("[4, 4096] (default: the preset's)"), std::string::npos) << v.out;
  auto p = run_gwrl("train vae" + common + " --preset tiny");
  EXPECT_EQ(p.code, 2);
  EXPECT_NE(p.out.find("unknown preset 'tiny' (known: cpu, paper)"), std::string::npos) << p.out;
}

}  // namespace
