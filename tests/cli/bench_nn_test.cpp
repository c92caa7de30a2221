// Runs `gwrl bench nn` on tiny settings: the JSON it prints has the documented keys with
// sane values (no timing thresholds here; those are for docs/benchmarks.md), and bad flags
// exit with code 2.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "common/run_binary.h"

namespace {

using gwrl::test::run_gwrl;

TEST(BenchNn, ListsTheCases) {
  auto r = run_gwrl("bench nn --list");
  EXPECT_EQ(r.code, 0);
  for (const char* name :
       {"gemm", "vae_ss_w64", "vae_ss_w256", "vae_ss_w1024", "vae_factory", "vae_factory_layers"})
    EXPECT_NE(r.out.find(name), std::string::npos) << name;
}

TEST(BenchNn, TinyRunPrintsTheJsonKeys) {
  auto r = run_gwrl(
      "bench nn --json --only gemm,vae_ss_w64 --batch 4 --threads 1 --min-seconds 0 "
      "--max-steps 1",
      false);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("threads").get<int>(), 1);
  EXPECT_EQ(j.at("batch").get<int>(), 4);
  EXPECT_GT(j.at("gemm_gflops").get<double>(), 0.0);
  EXPECT_GT(j.at("vae_ss_w64_train_samples_per_s").get<double>(), 0.0);
  EXPECT_GT(j.at("vae_ss_w64_train_gflops").get<double>(), 0.0);
  EXPECT_GT(j.at("vae_ss_w64_peak_rss_mib").get<double>(), 1.0);
  // 6 x multiply-adds of the width-64 models VAE, batch 4, as traced from its layers: by
  // hand, encoder 98 304 + 3 x 131 072, heads 6 144, conv-transposes 49 152 + 2 x 2 097 152,
  // RGB conv 786 432.
  EXPECT_NEAR(j.at("vae_ss_w64_train_gflop_per_step").get<double>(), 6.0 * 5527552 * 4 / 1e9, 1e-9);
  EXPECT_FALSE(j.contains("vae_ss_w256_train_samples_per_s"));
}

TEST(BenchNn, FactoryVaeCaseCountsTheModelsLayers) {
  auto r = run_gwrl("bench nn --json --only vae_factory --threads 1 --min-seconds 0 --max-steps 1",
                    false);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_GT(j.at("vae_factory_w16_train_samples_per_s").get<double>(), 0.0);
  EXPECT_GT(j.at("vae_factory_w32_train_gflops").get<double>(), 0.0);
  EXPECT_GT(j.at("vae_factory_w64_train_samples_per_s").get<double>(), 0.0);
  EXPECT_GT(j.at("vae_factory_w128_train_gflops").get<double>(), 0.0);
  // Width 16 by hand: encoder convs 393 216 + 3 x 131 072, heads 20 480, latent FC 5 120,
  // conv-transposes (8 channels) 65 536 + 262 144 + 1 048 576 + 4 194 304, RGB conv
  // 3 538 944 = 9 921 536 multiply-adds; x 6 for forward and backward, batch 32.
  EXPECT_NEAR(j.at("vae_factory_w16_train_gflop_per_step").get<double>(), 6.0 * 9921536 * 32 / 1e9,
              1e-9);
}

TEST(BenchNn, BadFlagsExit2) {
  EXPECT_EQ(run_gwrl("bench nn --only nosuchcase").code, 2);
  EXPECT_EQ(run_gwrl("bench nn --batch 1").code, 2);
  EXPECT_EQ(run_gwrl("bench nn --frobnicate").code, 2);
}

}  // namespace
