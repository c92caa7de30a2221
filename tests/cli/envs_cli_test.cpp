// `gwrl dataset`, `gwrl render` and `gwrl bench env` run as a user would run them.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "common/run_binary.h"
#include "common/temp_dir.h"

namespace {

namespace fs = std::filesystem;

using gwrl::test::run_gwrl;

TEST(EnvsCli, DatasetWritesFilesAndIsDeterministic) {
  const gwrl::test::TempDir dir_a("cli_ds_a"), dir_b("cli_ds_b");
  const fs::path &a = dir_a.path, &b = dir_b.path;
  const std::string flags =
      " --env simple-shapes --size 300 --held-out 10 --paired-fraction 0.01 "
      "--seed 4 --no-progress --out ";
  gwrl::test::RunResult r = run_gwrl("dataset" + flags + a.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("|M| = 3"), std::string::npos) << r.out;
  ASSERT_EQ(run_gwrl("dataset" + flags + b.string() + " --threads 2").code, 0);
  for (const char* f : {"data.gwds", "meta.json", "contact_sheet.png"})
    EXPECT_TRUE(fs::exists(a / f)) << f;
  std::ifstream fa(a / "data.gwds", std::ios::binary), fb(b / "data.gwds", std::ios::binary);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(fa), {}),
            std::string(std::istreambuf_iterator<char>(fb), {}));
  const auto meta = nlohmann::json::parse(std::ifstream(a / "meta.json"));
  EXPECT_EQ(meta.at("paired_size"), 3);
  EXPECT_EQ(meta.at("u_v_size"), 300);
  EXPECT_EQ(run_gwrl("dataset --size 20 --paired-fraction 2 --out " + a.string()).code, 2);
  EXPECT_EQ(run_gwrl("dataset --env nowhere --size 20 --out " + a.string()).code, 1);
  // The dataset table's ranges, as a config's dataset block is checked.
  const gwrl::test::RunResult small = run_gwrl("dataset --size 10 --out " + a.string());
  EXPECT_EQ(small.code, 2);
  EXPECT_NE(small.out.find("--size"), std::string::npos) << small.out;
  EXPECT_EQ(run_gwrl("dataset --size 20 --out-of-view 1.5 --out " + a.string()).code, 2);
  EXPECT_EQ(run_gwrl("dataset --out " + a.string()).code, 2);
}

TEST(EnvsCli, RenderWritesPngsAndStates) {
  const gwrl::test::TempDir dir("cli_render");
  const fs::path& d = dir.path;
  gwrl::test::RunResult r =
      run_gwrl("render --env simple-shapes --seed 2 --count 5 --out " + d.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(std::ifstream(d / "states.json"));
  ASSERT_EQ(j.at("states").size(), 5u);
  for (const auto& s : j.at("states")) {
    EXPECT_TRUE(fs::exists(d / s.at("file").get<std::string>()));
    EXPECT_EQ(s.at("attr").size(), 11u);
    EXPECT_TRUE(s.at("state").contains("theta"));
  }
}

TEST(EnvsCli, BenchEnvReportsEveryEnvironment) {
  gwrl::test::RunResult r = run_gwrl("bench env --json --seconds 0.05");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_GT(j.at("simple_shapes_steps_per_s").get<double>(), 0);
  EXPECT_GT(j.at("simple_shapes_render_per_s").get<double>(), 0);
}

}  // namespace
