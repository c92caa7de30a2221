// Stage executors (see executors.h): adapters to envs, models and rl.
#include "experiment/executors.h"

#include <filesystem>
#include <fstream>

#include "envs/dataset.h"
#include "envs/env.h"
#include "experiment/executors_impl.h"
#include "experiment/figures.h"
#include "experiment/results.h"
#include "experiment/robustness_figure.h"
#include "nn/threads.h"

namespace gwrl::experiment {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

int64_t iparam(const json& c, const char* key) { return int64_t(c.at(key).get<double>()); }

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + p.string());
}

json read_json_file(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  return json::parse(in);
}

void run_dataset(StageContext& ctx) {
  const auto& c = ctx.config;
  auto env = envs::make_env(c.at("env"));
  envs::DatasetSpec spec;
  spec.size = iparam(c, "size");
  spec.held_out_size = iparam(c, "held_out");
  spec.out_of_view = c.value("out_of_view", 0.0);  // left out of the config at its default
  spec.paired_fraction = 1.0;  // the low regime's pairs are chosen when training
  spec.seed = c.at("seed");
  spec.threads = ctx.threads;
  ctx.progress(0.0);
  envs::generate_dataset(*env, spec, ctx.out_dir, false, [&](double f) {
    ctx.check_cancelled();
    ctx.progress(f);
  });
  ctx.progress(1.0);
}

void run_report(StageContext& ctx) {
  std::vector<store::ResultRow> rows;
  for (const auto& [role, dir] : ctx.inputs) {
    const auto stage_rows = result_rows_from_json(read_json_file(fs::path(dir) / "results.json"));
    rows.insert(rows.end(), stage_rows.begin(), stage_rows.end());
  }
  const auto aggs = aggregate_results(rows);
  write_text(fs::path(ctx.out_dir) / "results.csv", results_csv(rows));
  write_text(fs::path(ctx.out_dir) / "results.md", results_markdown(aggs));
  write_text(fs::path(ctx.out_dir) / "summary.json", results_json(rows, aggs).dump(2));
  write_figures(aggs, ctx.out_dir);
  write_robustness_figures(aggs, ctx.out_dir);
}

}  // namespace

void use_stage_threads(const StageContext& ctx) {
  if (ctx.threads_now)
    nn::follow_num_threads(ctx.threads_now);
  else
    nn::set_num_threads(ctx.threads);
}

ExecutorMap default_executors() {
  ExecutorMap m;
  m["dataset"] = run_dataset;
  m["random"] = run_random;
  m["report"] = run_report;
  m["vae"] = run_vae;
  m["gw"] = run_gw;
  m["avae"] = run_avae;
  m["policy"] = run_policy;
  m["eval"] = run_eval;
  m["robust"] = run_robust;
  return m;
}

}  // namespace gwrl::experiment
