// The executor flags (see executor_flags.h).
#include "cli/executor_flags.h"

#include <vector>

#include "cli/setting_flags.h"
#include "util/args.h"

namespace gwrl::cli {
namespace {

// The --slurm-* flags of the executor block's settings (docs/cluster.md's table).
const std::vector<SettingFlag>& executor_flags() {
  static const std::vector<SettingFlag> f = {{"executor", "kind"},
                                             {"slurm-partition", "partition"},
                                             {"slurm-account", "account"},
                                             {"slurm-time", "time"},
                                             {"slurm-cpus", "cpus"},
                                             {"slurm-mem", "mem"},
                                             {"slurm-args", "sbatch_args"},
                                             {"slurm-requeue-before", "requeue_before_limit"},
                                             {"slurm-poll", "poll_seconds"},
                                             {"slurm-array-window", "array_window"},
                                             {"slurm-array-throttle", "array_throttle"}};
  return f;
}

// Only the fields the --executor/--slurm-* flags give, each read by the block's settings
// table (experiment/executor_options.h).
nlohmann::json flag_block(const ArgParser& args) {
  nlohmann::json block = nlohmann::json::object();
  bool flags = false;
  const SettingTable& table = experiment::executor_settings();
  block = read_setting_flags(args, table, executor_flags(), block, "gwrl", &flags);
  // --slurm-stage "vae:cpus=16,mem=32G;policy:cpus=2": a stage kind's resources.
  const SettingTable& stages = *table.find("stages")->table;
  for (const auto& part : split_list(args.get("slurm-stage"), ';')) {
    const auto colon = part.find(':');
    const Setting* kind = colon == std::string::npos ? nullptr : stages.find(part.substr(0, colon));
    if (!kind)
      throw UsageError("--slurm-stage wants KIND:field=value,... with KIND one of " +
                       join_names(stages.names()) + ": '" + part + "'");
    nlohmann::json& stage = block["stages"][kind->name];
    if (stage.is_null()) stage = nlohmann::json::object();
    for (const auto& fv : split_list(part.substr(colon + 1), ',')) {
      try {
        stage = kind->table->read_override_json(fv, "", stage);
      } catch (const SettingError& e) {
        throw UsageError("--slurm-stage " + kind->name + ": " + e.what());
      }
    }
  }
  return block;
}

}  // namespace

nlohmann::json executor_block(const ArgParser& args, const nlohmann::json& config,
                              const nlohmann::json& stored) {
  nlohmann::json block = stored.is_object() ? stored : nlohmann::json::object();
  if (config.is_object() && config.contains("executor"))
    block = experiment::overlay_executor(block, config["executor"]);
  return experiment::overlay_executor(block, flag_block(args));
}

bool executor_flags_given(const ArgParser& args) { return !flag_block(args).empty(); }

experiment::ExecutorChoice executor_choice(const ArgParser& args, const nlohmann::json& config) {
  return experiment::read_executor(executor_block(args, config, nlohmann::json::object()),
                                   executor_flags_given(args) ? "executor" : "config.executor");
}

void add_executor_flags(ArgParser& args) {
  add_setting_flags(args, experiment::executor_settings(), executor_flags(),
                    "default: the config's, else the table's");
  args.option("slurm-stage", "", "per stage kind: \"vae:cpus=16,mem=32G,time=1-0;policy:cpus=2\"");
}

}  // namespace gwrl::cli
