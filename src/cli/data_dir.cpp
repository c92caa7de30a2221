// `gwrl remove` deletes an experiment's rows from a data directory; `gwrl gc` then
// deletes the stage outputs no remaining experiment refers to (experiment/cache_gc.h).
#include <cstdio>

#include "cli/command.h"
#include "experiment/cache_gc.h"
#include "experiment/service.h"
#include "util/args.h"

namespace gwrl::cli {
namespace {

experiment::ServiceOptions existing_data_dir(const std::string& data) {
  existing_run_store(data);
  experiment::ServiceOptions o;
  o.data_dir = data;
  return o;
}

int remove_experiment(const std::vector<std::string>& argv) {
  ArgParser args("gwrl remove",
                 "Delete an experiment's rows (stages, metrics, results) from a data directory; "
                 "its stage outputs stay in the cache for other experiments until `gwrl gc`.");
  args.option("experiment", "", "experiment id", true)
      .option("data", "gwrl-data", "data directory");
  if (!args.parse(argv)) return 0;
  experiment::ExperimentService service(existing_data_dir(args.get("data")));
  const int64_t id = args.get_int("experiment");
  service.remove(id);
  std::printf("removed experiment %lld\n", (long long)id);
  return 0;
}

int gc(const std::vector<std::string>& argv) {
  ArgParser args(
      "gwrl gc",
      "Delete the cached stage outputs that no experiment of the data directory refers to.");
  args.option("data", "gwrl-data", "data directory")
      .flag("dry-run", "list what would be deleted, delete nothing");
  if (!args.parse(argv)) return 0;
  const std::string data = args.get("data");
  experiment::ExperimentService service(existing_data_dir(data));
  const bool dry = args.get_flag("dry-run");
  const auto report = experiment::collect_garbage(service, data, dry);
  for (const auto& dir : report.removed)
    std::printf("%s%s\n", dry ? "would delete " : "deleted ", dir.c_str());
  std::printf("%s %zu directories, %.1f MiB; %d stage outputs kept\n", dry ? "would free" : "freed",
              report.removed.size(), double(report.bytes) / (1024.0 * 1024.0), report.kept);
  return 0;
}

CommandRegistrar reg_remove({"remove", "delete an experiment from a data directory",
                             remove_experiment});
CommandRegistrar reg_gc({"gc", "delete cached stage outputs no experiment refers to", gc});

}  // namespace
}  // namespace gwrl::cli
