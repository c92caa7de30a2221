// `gwrl figures` writes an experiment's Figure 3 style SVG bar charts, and its failing-sensor
// line charts when it has a robustness block.
#include "experiment/figures.h"

#include <cstdio>

#include "cli/command.h"
#include "experiment/results.h"
#include "experiment/robustness_figure.h"
#include "store/run_store.h"
#include "util/args.h"

namespace gwrl::cli {
namespace {

int figures(const std::vector<std::string>& argv) {
  ArgParser args("gwrl figures",
                 "Write SVG bar charts of an experiment laid out like the paper's Figure 3.");
  args.option("experiment", "", "experiment id", true)
      .option("out", "", "output directory", true)
      .option("data", "gwrl-data", "data directory");
  if (!args.parse(argv)) return 0;
  store::RunStore store(existing_run_store(args.get("data")));
  const int64_t id = args.get_int("experiment");
  if (!store.experiment(id)) throw std::runtime_error("no experiment " + std::to_string(id));
  const auto rows = store.results(id);
  if (rows.empty())
    throw std::runtime_error("experiment " + std::to_string(id) + " has no results yet");
  const auto aggs = experiment::aggregate_results(rows);
  for (const auto& p : experiment::write_figures(aggs, args.get("out")))
    std::printf("%s\n", p.c_str());
  for (const auto& p : experiment::write_robustness_figures(aggs, args.get("out")))
    std::printf("%s\n", p.c_str());
  return 0;
}

CommandRegistrar reg({"figures", "write an experiment's Figure 3 style SVG charts", figures});

}  // namespace
}  // namespace gwrl::cli
