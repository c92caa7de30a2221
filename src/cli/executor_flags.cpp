// The executor flags (see executor_flags.h).
#include "cli/executor_flags.h"

#include <cstdlib>
#include <sstream>
#include <vector>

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

}  // namespace

// The executor block: the config's "executor" field with the --executor/--slurm-* flags
// over it (the same reader validates both, experiment/executor_options.h).
experiment::ExecutorChoice executor_choice(const ArgParser& args, const nlohmann::json& config) {
  nlohmann::json block = config.is_object() && config.contains("executor")
                             ? config["executor"]
                             : nlohmann::json::object();
  bool flags = false;
  auto set = [&](const char* flag, const char* field) {
    if (!args.given(flag)) return;
    block[field] = args.get(flag);
    flags = true;
  };
  set("executor", "kind");
  set("slurm-partition", "partition");
  set("slurm-account", "account");
  set("slurm-time", "time");
  set("slurm-mem", "mem");
  if (args.given("slurm-cpus")) block["cpus"] = args.get_int("slurm-cpus");
  if (args.given("slurm-args")) block["sbatch_args"] = split_words(args.get("slurm-args"), ' ');
  if (args.given("slurm-requeue-before"))
    block["requeue_before_limit"] = args.get_int("slurm-requeue-before");
  if (args.given("slurm-poll")) block["poll_seconds"] = args.get_double("slurm-poll");
  // --slurm-stage "vae:cpus=16,mem=32G;policy:cpus=2"
  for (const auto& part : split_words(args.get("slurm-stage"), ';')) {
    const auto colon = part.find(':');
    if (colon == std::string::npos)
      throw UsageError("--slurm-stage wants KIND:field=value,...: '" + part + "'");
    auto& stage = block["stages"][part.substr(0, colon)];
    for (const auto& fv : split_words(part.substr(colon + 1), ',')) {
      const auto eq = fv.find('=');
      if (eq == std::string::npos)
        throw UsageError("--slurm-stage wants field=value: '" + fv + "'");
      const std::string f = fv.substr(0, eq), v = fv.substr(eq + 1);
      stage[f] = f == "cpus" ? nlohmann::json(std::atoll(v.c_str())) : nlohmann::json(v);
    }
  }
  flags |= args.given("slurm-stage");
  return experiment::read_executor(block, flags ? "executor" : "config.executor");
}

void add_executor_flags(ArgParser& args) {
  args.option("executor", "",
              "where stages run: local (this process, the default) or slurm "
              "(one batch job each; docs/cluster.md)")
      .option("slurm-partition", "", "Slurm partition of the stages' jobs")
      .option("slurm-account", "", "Slurm account to charge")
      .option("slurm-time", "", "time limit of each job (Slurm's forms: minutes, H:M:S, D-H:M:S)")
      .option("slurm-cpus", "", "CPUs of each job (default 1)")
      .option("slurm-mem", "", "memory of each job (e.g. 8G)")
      .option("slurm-stage", "", "per stage kind: \"vae:cpus=16,mem=32G,time=1-0;policy:cpus=2\"")
      .option("slurm-args", "", "more sbatch arguments, space-separated")
      .option("slurm-requeue-before", "",
              "seconds before the limit at which a job checkpoints and requeues (default 120)")
      .option("slurm-poll", "", "seconds between squeue polls (default 2)");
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
