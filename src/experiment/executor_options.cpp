// The executor block's reader (see executor_options.h).
#include "experiment/executor_options.h"

#include "experiment/stages.h"

namespace gwrl::experiment {
using nlohmann::json;

namespace {

using T = Setting::Type;
const char* const kName = "[A-Za-z0-9_.,+-]+";
// Slurm's --time forms: M, M:S, H:M:S, D-H, D-H:M, D-H:M:S.
const char* const kTime = "\\d+(:\\d{1,2}){0,2}|\\d+-\\d{1,2}(:\\d{1,2}){0,2}";
const char* const kMem = "\\d+[KMGT]?";
const char* const kTimeHelp = "a Slurm time (minutes, H:M:S or D-H:M:S)";

// One job's resources: the block's (for every stage) or a stage kind's, over the block's.
const SettingTable& resource_settings() {
  static const SettingTable t(
      "resources",
      {{"cpus", T::kInt, 1, 1024, 1, {}, "CPUs of each job (--cpus-per-task), its threads"},
       Setting::string("mem", "", kMem, "a Slurm memory size (e.g. 8G)",
                       "memory of each job (--mem; empty: the cluster's default)"),
       Setting::string("time", "", kTime, kTimeHelp,
                       "time limit of each job (--time; empty: the partition's)"),
       Setting::string("partition", "", kName, "a partition name",
                       "partition of each job (--partition; empty: the cluster's default)")});
  return t;
}

const SettingTable& stage_settings() {
  static const SettingTable t = [] {
    std::vector<Setting> kinds;
    for (const char* kind :
         {"dataset", "vae", "gw", "avae", "random", "policy", "eval", "report"}) {
      stage_code_version(kind);  // a stage kind the runner knows
      kinds.push_back(Setting::nested(kind, resource_settings(),
                                      "this stage kind's resources, over the block's"));
    }
    return SettingTable("stages", std::move(kinds));
  }();
  return t;
}

SlurmResources resources(const json& v) {
  return {v.value("cpus", 0), v.value("mem", ""), v.value("time", ""), v.value("partition", "")};
}

}  // namespace

const SettingTable& executor_settings() {
  static const SettingTable t = [] {
    std::vector<Setting> s = {
        Setting::choice("kind", {"local", "slurm"}, "local",
                        "where stages run: this process, or one Slurm batch job each")};
    for (const auto& r : resource_settings().settings()) s.push_back(r);
    s.push_back(Setting::string("account", "", kName, "an account name",
                                "Slurm account to charge (--account)"));
    s.push_back({"requeue_before_limit",
                 T::kInt,
                 0,
                 86400,
                 120,
                 {},
                 "seconds before the time limit at which a job checkpoints and requeues itself "
                 "(--signal=B:USR1@N); 0: the limit fails the stage"});
    s.push_back(
        {"poll_seconds", T::kNumber, 0.2, 600, 2, {}, "how often the controller polls squeue"});
    s.push_back({"grace_seconds",
                 T::kNumber,
                 0,
                 3600,
                 10,
                 {},
                 "how long a job Slurm says ended may take to show its status file (NFS caching)"});
    s.push_back({"array_window",
                 T::kNumber,
                 0,
                 60,
                 1,
                 {},
                 "seconds within which ready policy or eval stages are gathered into one job "
                 "array; 0: one job per stage"});
    s.push_back({"array_throttle",
                 T::kInt,
                 0,
                 100000,
                 0,
                 {},
                 "at most this many tasks of a job array run at once (--array=...%N); 0: no cap"});
    s.push_back(Setting::string_list("sbatch_args", {}, "-.*",
                                     "an sbatch option like \"--qos=normal\"",
                                     "more sbatch arguments, passed as they are"));
    s.push_back(
        Setting::nested("stages", stage_settings(), "per stage kind: resources over the block's"));
    return SettingTable("executor", std::move(s));
  }();
  return t;
}

ExecutorChoice read_executor(const json& j, const std::string& path) {
  // Checked over nothing: `given` holds just the fields `j` has, each checked.
  const json given = executor_settings().read_json(j, path, json::object());
  ExecutorChoice c;
  c.kind = given.value("kind", "local");
  if (c.kind == "local") {
    for (const auto& [name, value] : given.items())
      if (name != "kind")
        throw SettingError(field_path(path, name), "only for \"kind\": \"slurm\"");
    return c;
  }
  const json v = executor_settings().read_json(j, path, executor_settings().defaults_json(""));
  SlurmOptions& o = c.slurm;
  o.defaults = resources(v);
  o.account = v.at("account");
  o.requeue_before_limit = v.at("requeue_before_limit");
  o.poll_seconds = v.at("poll_seconds");
  o.grace_seconds = v.at("grace_seconds");
  o.array_window = v.at("array_window");
  o.array_throttle = v.at("array_throttle");
  o.extra_args = v.at("sbatch_args").get<std::vector<std::string>>();
  // A stage kind's resources are the fields it gives (checked above); the rest, 0 and "",
  // are the block's.
  if (j.contains("stages"))
    for (const auto& [kind, r] : j["stages"].items()) o.per_kind[kind] = resources(r);
  return c;
}

json overlay_executor(json base, const json& over) {
  if (!base.is_object() || !over.is_object()) return over.is_object() ? over : base;
  if (over.contains("kind") && over["kind"] != base.value("kind", json("local"))) return over;
  for (auto it = over.begin(); it != over.end(); ++it) base[it.key()] = it.value();
  return base;
}

}  // namespace gwrl::experiment
