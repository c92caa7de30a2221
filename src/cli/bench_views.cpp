// `gwrl bench views`: what the dashboard's view of a running experiment costs: the time
// left of a preset's experiment (its stage estimates and the replay of the runner's
// schedule), with its first stages done, one running and the rest pending, as
// GET /api/experiments and every store change compute it.
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/command.h"
#include "experiment/config.h"
#include "experiment/presets.h"
#include "experiment/stage_record.h"
#include "experiment/stages.h"
#include "experiment/time_left.h"
#include "store/run_store.h"
#include "util/args.h"

namespace gwrl::cli {
namespace {

int run_bench_views(const std::vector<std::string>& args) {
  ArgParser p("gwrl bench views", "the time left of a running preset experiment, per estimate");
  p.option("preset", "standard", "the experiment")
      .option("seconds", "1.0", "wall time of the measurement")
      .option("slots", "2", "stages at once in the replay")
      .flag("json", "print one JSON object instead of a line");
  if (!p.parse(args)) return 0;
  const double seconds = p.get_double("seconds");
  if (!(seconds > 0)) throw UsageError("gwrl bench views: --seconds must be positive");
  const auto specs = experiment::expand_stages(
      experiment::parse_config(experiment::preset_config(p.get("preset"))));
  // Every dataset and VAE stage done (the costs measured from them), the first GW running.
  const double now = store::now_seconds();
  std::vector<store::StageRecord> records;
  experiment::StageCosts costs;
  bool running = false;
  for (const auto& s : specs) {
    store::StageRecord r = experiment::pending_stage_record(s);
    r.id = int64_t(records.size()) + 1;
    if (s.kind == "dataset" || s.kind == "vae") {
      r.status = "done";
      r.started_at = now - 1000;
      r.finished_at = now - 400;
      costs.add(r);
    } else if (!running && s.kind == "gw") {
      r.status = "running";
      r.started_at = now - 100;
      r.progress = 0.3;
      running = true;
    }
    records.push_back(r);
  }
  const int slots = int(p.get_int("slots"));
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  int64_t n = 0;
  double elapsed = 0, total = 0;
  while (elapsed < seconds) {
    total += experiment::experiment_time_left(records, costs, slots, now).seconds;
    ++n;
    elapsed = std::chrono::duration<double>(clock::now() - start).count();
  }
  const double ms = 1000 * elapsed / double(n);
  if (p.get_flag("json")) {
    std::printf("%s\n", nlohmann::json({{"stages", records.size()},
                                        {"time_left_ms", ms},
                                        {"estimate_s", total / double(n)}})
                            .dump(2)
                            .c_str());
  } else {
    std::printf("%s: %zu stages, time left estimated in %.3f ms (%.0f s left)\n",
                p.get("preset").c_str(), records.size(), ms, total / double(n));
  }
  return 0;
}

const CommandRegistrar kBenchViews{
    {"bench views", "the dashboard's time-left estimate of a running preset, ms", run_bench_views}};

}  // namespace
}  // namespace gwrl::cli
