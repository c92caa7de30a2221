// Test stage executors for the pipeline machinery: the real dataset, random-policy and
// report executors, plus small stand-ins for the training kinds that write an output
// derived from their inputs, checkpoint their progress (so a resumed stage continues),
// poll cancellation and report metrics. Counting executions goes through the run store's
// stage_runs table, so it also works across processes.
#pragma once

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "common/temp_dir.h"
#include "experiment/executors.h"
#include "experiment/results.h"
#include "experiment/service.h"
#include "experiment/stage_context.h"
#include "store/sha256.h"

namespace gwrl::test {

namespace fs = std::filesystem;

inline std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A training stand-in: `steps` steps of `step_ms` each, checkpointed every step.
inline experiment::Executor stepping_executor(int steps, int step_ms) {
  return [steps, step_ms](experiment::StageContext& ctx) {
    std::string digest = ctx.key;
    digest += '|';
    digest += ctx.config.dump();
    for (const auto& [role, dir] : ctx.inputs) {
      digest += '|';
      digest += read_file(fs::path(dir) / "output.txt");
    }
    const fs::path ckpt = fs::path(ctx.out_dir) / "checkpoint.txt";
    int start = 0;
    if (fs::exists(ckpt)) start = std::stoi(read_file(ckpt));
    for (int i = start; i < steps; ++i) {
      ctx.check_cancelled();
      std::this_thread::sleep_for(std::chrono::milliseconds(step_ms));
      ctx.metrics(i, "loss", 1.0 / (i + 1));
      ctx.progress(double(i + 1) / steps);
      // Atomic like a real checkpoint: a kill mid-write must not leave a torn file.
      std::ofstream(ckpt.string() + ".tmp") << (i + 1);
      fs::rename(ckpt.string() + ".tmp", ckpt);
    }
    std::ofstream(fs::path(ctx.out_dir) / "output.txt") << store::sha256_hex(digest);
  };
}

// Eval stand-in: result rows computed from the policy output, deterministic.
inline void eval_executor(experiment::StageContext& ctx) {
  const std::string policy = read_file(fs::path(ctx.input("policy")) / "output.txt");
  const auto& c = ctx.config;
  for (const auto& test : c.at("test_modalities")) {
    const std::string modality = test;
    const double mean =
        -double(std::stoul(store::sha256_hex(policy + modality).substr(0, 6), nullptr, 16) % 1000);
    ctx.results.push_back(experiment::eval_result_row(c, modality, mean, -2000));
  }
  std::ofstream(fs::path(ctx.out_dir) / "output.txt") << policy;
}

inline experiment::ExecutorMap fixture_executors(int step_ms = 2) {
  auto m = experiment::default_executors();
  m["vae"] = stepping_executor(10, step_ms);
  m["gw"] = stepping_executor(10, step_ms);
  m["avae"] = stepping_executor(10, step_ms);
  m["policy"] = stepping_executor(10, step_ms);
  m["eval"] = eval_executor;
  // Inputs read output.txt; give the real dataset and random stages one too.
  auto dataset = m["dataset"];
  m["dataset"] = [dataset](experiment::StageContext& ctx) {
    dataset(ctx);
    std::ofstream(fs::path(ctx.out_dir) / "output.txt")
        << store::sha256_file(ctx.out_dir + "/data.gwds");
  };
  auto random = m["random"];
  m["random"] = [random](experiment::StageContext& ctx) {
    random(ctx);
    std::ofstream(fs::path(ctx.out_dir) / "output.txt")
        << read_file(fs::path(ctx.out_dir) / "random.json");
  };
  return m;
}

// A service on `data_dir` with the fixture executors, two stages at once.
inline experiment::ServiceOptions fixture_options(const std::string& data_dir, int step_ms = 2) {
  experiment::ServiceOptions o;
  o.data_dir = data_dir;
  o.concurrency = 2;
  o.executors = fixture_executors(step_ms);
  return o;
}

}  // namespace gwrl::test
