// `gwrl run`: runs an experiment (a preset or a JSON config) to the end with live
// progress in the terminal, resuming an unfinished run of the same config.
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "cli/command.h"
#include "cli/executor_flags.h"
#include "experiment/config.h"
#include "experiment/presets.h"
#include "experiment/results.h"
#include "experiment/service.h"
#include "experiment/time_left.h"
#include "store/run_store.h"
#include "store/sha256.h"
#include "util/args.h"
#include "util/progress.h"

namespace gwrl::cli {
namespace {
namespace fs = std::filesystem;

volatile std::sig_atomic_t g_interrupted = 0;
void on_signal(int) { g_interrupted = 1; }

nlohmann::json load_config(const ArgParser& args) {
  if (args.given("preset") == args.given("config"))
    throw UsageError("give exactly one of --preset NAME or --config FILE");
  if (args.given("preset")) {
    try {
      return experiment::preset_config(args.get("preset"));
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
  }
  std::ifstream in(args.get("config"));
  if (!in) throw std::runtime_error("cannot read config file " + args.get("config"));
  std::stringstream ss;
  ss << in.rdbuf();
  return experiment::parse_config_json(ss.str());
}

// The store's measured stage times, re-read every 30 s (they change as stages finish).
class CostCache {
 public:
  const experiment::StageCosts& get(experiment::ExperimentService& service) {
    const double now = store::now_seconds();
    if (now - read_at_ > 30) {
      costs_ = {};
      for (const auto& e : service.list())
        for (const auto& s : service.stages(e.id)) costs_.add(s);
      read_at_ = now;
    }
    return costs_;
  }

 private:
  experiment::StageCosts costs_;
  double read_at_ = -1e9;
};

// "vae/simple-shapes 42% (3m10s left) | ...", and the bar's time left for the experiment.
std::string running_status(experiment::ExperimentService& service, int64_t id, CostCache& costs,
                           ProgressBar& bar) {
  const auto stages = service.stages(id);
  const auto left = experiment::experiment_time_left(
      stages, costs.get(service), service.parallel_stages(id), store::now_seconds());
  bar.set_eta(left.seconds, left.unknown > 0 || left.queue_bound);
  std::string s;
  for (const auto& st : stages)
    if (st.status == "running") {
      if (!s.empty()) s += " | ";
      s += st.key + " " + std::to_string(int(st.progress * 100)) + "%";
      if (!st.job.empty()) s += " (" + st.job + ")";
      const auto it = left.stages.find(st.id);
      if (it != left.stages.end() && it->second.seconds)
        s += " (" + format_duration(*it->second.seconds) + " left)";
    }
  return s;
}

// The executor block stored with the experiment this command resumes (--resume ID, or an
// unfinished one of the same config), {} if none: read before the service opens the store,
// since the launcher is part of it.
nlohmann::json stored_executor(const ArgParser& args, const nlohmann::json& config) {
  const fs::path db = fs::path(args.get("data")) / "gwrl.db";
  if (!fs::exists(db) || (!args.given("resume") && args.get_flag("new")))
    return nlohmann::json::object();
  store::RunStore store(db.string());
  std::optional<store::ExperimentRecord> e;
  if (args.given("resume"))
    e = store.experiment(args.get_int("resume"));
  else
    e = store.find_unfinished(store::sha256_hex(experiment::parse_config(config).canonical()));
  if (!e || e->executor.empty()) return nlohmann::json::object();
  try {
    return nlohmann::json::parse(e->executor);
  } catch (const nlohmann::json::exception&) {
    return nlohmann::json::object();  // a damaged block: the flags and config decide
  }
}

int run(const std::vector<std::string>& argv) {
  ArgParser args("gwrl run",
                 "Run an experiment of the paper: dataset, VAE, GW models, policies, evaluation.");
  args.option("preset", "", "a named experiment: quick, standard, paper, smoke")
      .option("config", "", "a JSON experiment config (docs/pipeline.md)")
      .option("data", "gwrl-data", "data directory (run store and stage outputs)")
      .option("concurrency", "0", "stages at once (0 = number of cores)")
      .option("resume", "", "resume experiment ID instead of starting one")
      .flag("new", "start a new experiment even if an unfinished one has the same config")
      .flag("quiet", "no progress bar")
      .flag("print-config",
            "print the resolved config (every setting, the tables' defaults filled in) and stop");
  add_executor_flags(args);
  if (!args.parse(argv)) return 0;
  if (args.get_flag("print-config")) {
    try {
      std::printf("%s\n", experiment::parse_config(load_config(args)).to_json().dump(2).c_str());
    } catch (const experiment::ConfigError& e) {
      std::fprintf(stderr, "gwrl run: invalid config: %s\n", e.what());
      return 2;
    }
    return 0;
  }

  experiment::ServiceOptions opts;
  opts.data_dir = args.get("data");
  opts.concurrency = int(args.get_int("concurrency"));
  int64_t id = 0;
  bool resumed = false, slurm = false;
  std::unique_ptr<experiment::ExperimentService> service;
  try {
    const nlohmann::json config = args.given("resume") ? nlohmann::json() : load_config(args);
    // A resumed experiment runs where it ran before unless the config or flags say otherwise.
    const nlohmann::json block = executor_block(args, config, stored_executor(args, config));
    const std::string path =
        args.given("resume") || executor_flags_given(args) ? "executor" : "config.executor";
    slurm = experiment::read_executor(block, path).kind == "slurm";
    // The experiment keeps the block (the service stores it), so that --resume runs it
    // where it ran; the service builds its launcher (and fails here without sbatch).
    opts.executor = block;
    // Jobs in flight; each is watched by a thread that mostly sleeps.
    if (slurm && opts.concurrency > 0) opts.jobs_in_flight = opts.concurrency;
    if (args.given("resume")) {
      service = std::make_unique<experiment::ExperimentService>(opts);
      id = args.get_int("resume");
      if (!block.empty()) service->set_executor(id, block, path);
      service->start(id);
      resumed = true;
    } else {
      experiment::parse_config(config);  // refuse a bad config before opening anything
      service = std::make_unique<experiment::ExperimentService>(opts);
      nlohmann::json with_block = config;
      if (!block.empty()) with_block["executor"] = block;
      id = args.get_flag("new") ? service->create(with_block)
                                : service->create_or_resume(with_block, &resumed);
    }
  } catch (const experiment::ConfigError& e) {
    std::fprintf(stderr, "gwrl run: invalid config: %s\n", e.what());
    return 2;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  auto sum = service->summary(id);
  std::fprintf(stderr, "experiment %lld '%s' (%s): %d stages, %d already done; data in %s\n",
               (long long)id, sum.experiment.name.c_str(), resumed ? "resumed" : "new", sum.total,
               sum.done, opts.data_dir.c_str());
  ProgressBar bar("stages", sum.total, !args.get_flag("quiet"));
  CostCache costs;
  while (!service->wait_for(id, 500)) {
    if (g_interrupted) break;
    sum = service->summary(id);
    bar.update(sum.done, running_status(*service, id, costs, bar));
  }
  if (g_interrupted) {
    service.reset();  // interrupts running stages; they resume from their checkpoints
    std::fprintf(stderr,
                 "\ninterrupted: run the same command again (or --resume %lld) to continue%s\n",
                 (long long)id, slurm ? "; the Slurm jobs run on, and it re-attaches to them" : "");
    return 130;
  }
  sum = service->summary(id);
  bar.finish(sum.experiment.status);
  std::fprintf(
      stderr, "experiment %lld %s: %d done (%d reused from cache), %d failed, %d blocked\n",
      (long long)id, sum.experiment.status.c_str(), sum.done, sum.cached, sum.failed, sum.blocked);
  if (!sum.experiment.error.empty())
    std::fprintf(stderr, "first error: %s\n", sum.experiment.error.c_str());
  const auto rows = service->results(id);
  if (!rows.empty())
    std::printf("%s", experiment::results_markdown(experiment::aggregate_results(rows)).c_str());
  for (const auto& st : service->stages(id))
    if (st.kind == "report" && st.status == "done")
      std::fprintf(stderr, "tables and figures: %s/%s\n", opts.data_dir.c_str(), st.dir.c_str());
  return sum.experiment.status == "done" ? 0 : 1;
}

CommandRegistrar reg({"run", "run an experiment (--preset quick|standard|paper or --config FILE)",
                      run});

}  // namespace
}  // namespace gwrl::cli
