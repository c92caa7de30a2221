// The executor flags (see executor_flags.h).
#include "cli/executor_flags.h"

#include <sstream>
#include <vector>

#include "cli/setting_flags.h"
#include "experiment/slurm_launcher.h"

namespace gwrl::cli {
namespace {

std::vector<std::string> split_words(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string w;
  while (std::getline(ss, w, sep))
    if (!w.empty()) out.push_back(w);
  return out;
}

// The --slurm-* flags of the executor block's settings (docs/cluster.md's table).
const std::vector<SettingFlag>& executor_flags() {
  static const std::vector<SettingFlag> f = {
      {"executor", "kind"},          {"slurm-partition", "partition"},
      {"slurm-account", "account"},  {"slurm-time", "time"},
      {"slurm-cpus", "cpus"},        {"slurm-mem", "mem"},
      {"slurm-args", "sbatch_args"}, {"slurm-requeue-before", "requeue_before_limit"},
      {"slurm-poll", "poll_seconds"}};
  return f;
}

}  // namespace

// The executor block: the config's "executor" field with the --executor/--slurm-* flags
// over it, each read by the block's settings table (experiment/executor_options.h).
experiment::ExecutorChoice executor_choice(const ArgParser& args, const nlohmann::json& config) {
  nlohmann::json block = config.is_object() && config.contains("executor")
                             ? config["executor"]
                             : nlohmann::json::object();
  bool flags = false;
  const SettingTable& table = experiment::executor_settings();
  block = read_setting_flags(args, table, executor_flags(), block, "gwrl", &flags);
  // --slurm-stage "vae:cpus=16,mem=32G;policy:cpus=2": a stage kind's resources.
  const SettingTable& stages = *table.find("stages")->table;
  for (const auto& part : split_words(args.get("slurm-stage"), ';')) {
    const auto colon = part.find(':');
    const Setting* kind = colon == std::string::npos ? nullptr : stages.find(part.substr(0, colon));
    if (!kind)
      throw UsageError("--slurm-stage wants KIND:field=value,... with KIND one of " +
                       join_names(stages.names()) + ": '" + part + "'");
    nlohmann::json& stage = block["stages"][kind->name];
    if (stage.is_null()) stage = nlohmann::json::object();
    for (const auto& fv : split_words(part.substr(colon + 1), ',')) {
      try {
        stage = kind->table->read_override_json(fv, "", stage);
      } catch (const SettingError& e) {
        throw UsageError("--slurm-stage " + kind->name + ": " + e.what());
      }
    }
  }
  flags |= args.given("slurm-stage");
  return experiment::read_executor(block, flags ? "executor" : "config.executor");
}

void add_executor_flags(ArgParser& args) {
  add_setting_flags(args, experiment::executor_settings(), executor_flags(),
                    "default: the config's, else the table's");
  args.option("slurm-stage", "", "per stage kind: \"vae:cpus=16,mem=32G,time=1-0;policy:cpus=2\"");
}

std::shared_ptr<experiment::StageLauncher> stage_launcher(const ArgParser& args,
                                                          const nlohmann::json& config,
                                                          const std::string& data_dir) {
  auto choice = executor_choice(args, config);
  if (choice.kind != "slurm") return nullptr;
  choice.slurm.data_dir = data_dir;
  return experiment::make_slurm_launcher(choice.slurm);
}

}  // namespace gwrl::cli
