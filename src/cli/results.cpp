// `gwrl results` prints an experiment's result table (CSV, JSON or Markdown);
// `gwrl experiments` lists the experiments of a data directory.
#include "experiment/results.h"

#include <cstdio>

#include "cli/command.h"
#include "store/run_store.h"
#include "util/args.h"

namespace gwrl::cli {
namespace {

std::unique_ptr<store::RunStore> open_store(const std::string& data) {
  return std::make_unique<store::RunStore>(existing_run_store(data));
}

int results(const std::vector<std::string>& argv) {
  ArgParser args("gwrl results", "Print the result table of an experiment.");
  args.option("experiment", "", "experiment id", true)
      .option("format", "md",
              "csv (one row per seed and test), json (rows and aggregates), md (aggregates) or "
              "robust (the failing-sensor conditions side by side)")
      .option("data", "gwrl-data", "data directory")
      .flag("paper", "md: add a column with what the paper reports for each bar");
  if (!args.parse(argv)) return 0;
  const std::string format = args.get("format");
  if (format != "csv" && format != "json" && format != "md" && format != "robust")
    throw UsageError("--format must be csv, json, md or robust (got '" + format + "')");
  auto store = open_store(args.get("data"));
  const int64_t id = args.get_int("experiment");
  if (!store->experiment(id)) throw std::runtime_error("no experiment " + std::to_string(id));
  const auto rows = store->results(id);
  if (format == "csv")
    std::printf("%s", experiment::results_csv(rows).c_str());
  else if (format == "robust")
    std::printf("%s", experiment::robustness_markdown(experiment::aggregate_results(rows)).c_str());
  else if (format == "json")
    std::printf(
        "%s\n",
        experiment::results_json(rows, experiment::aggregate_results(rows)).dump(2).c_str());
  else if (args.get_flag("paper"))
    std::printf(
        "%s", experiment::results_markdown_with_paper(experiment::aggregate_results(rows)).c_str());
  else
    std::printf("%s", experiment::results_markdown(experiment::aggregate_results(rows)).c_str());
  return 0;
}

int experiments(const std::vector<std::string>& argv) {
  ArgParser args("gwrl experiments", "List the experiments in a data directory.");
  args.option("data", "gwrl-data", "data directory");
  if (!args.parse(argv)) return 0;
  auto store = open_store(args.get("data"));
  std::printf("%-5s %-12s %-12s %-8s %s\n", "id", "name", "status", "stages", "done");
  for (const auto& e : store->experiments()) {
    int total = 0, done = 0;
    for (const auto& s : store->stages(e.id)) {
      total++;
      done += s.status == "done";
    }
    std::printf("%-5lld %-12s %-12s %-8d %d\n", (long long)e.id, e.name.c_str(), e.status.c_str(),
                total, done);
  }
  return 0;
}

CommandRegistrar reg_results({"results", "print an experiment's result table (csv, json, md)",
                              results});
CommandRegistrar reg_list({"experiments", "list the experiments of a data directory", experiments});

}  // namespace
}  // namespace gwrl::cli
