// The executor block's reader (see executor_options.h).
#include "experiment/executor_options.h"

#include <algorithm>
#include <regex>

#include "experiment/stages.h"

namespace gwrl::experiment {
using nlohmann::json;

namespace {

const std::vector<std::string> kStringFields = {"kind", "partition", "account", "time", "mem"};

std::string field(const std::string& path, const std::string& name) {
  return path.empty() ? name : path + "." + name;
}

std::string read_string(const json& j, const std::string& path, const std::regex& format,
                        const std::string& expected) {
  if (!j.is_string()) throw SettingError(path, "must be a string (got " + show_json(j) + ")");
  const std::string s = j.get<std::string>();
  if (!std::regex_match(s, format)) throw SettingError(path, "'" + s + "' is not " + expected);
  return s;
}

const std::regex kName("[A-Za-z0-9_.,+-]+");
// Slurm's --time forms: M, M:S, H:M:S, D-H, D-H:M, D-H:M:S.
const std::regex kTime("\\d+(:\\d{1,2}){0,2}|\\d+-\\d{1,2}(:\\d{1,2}){0,2}");
const std::regex kMem("\\d+[KMGT]?");

// The string and numeric fields of one resources object ({cpus, mem, time, partition}).
SlurmResources read_resources(const json& j, const std::string& path, bool top) {
  SlurmResources r;
  if (j.contains("partition"))
    r.partition = read_string(j["partition"], field(path, "partition"), kName, "a partition name");
  if (j.contains("time"))
    r.time = read_string(j["time"], field(path, "time"), kTime,
                         "a Slurm time (minutes, H:M:S or D-H:M:S)");
  if (j.contains("mem"))
    r.mem = read_string(j["mem"], field(path, "mem"), kMem, "a Slurm memory size (e.g. 8G)");
  if (j.contains("cpus")) {
    const json n = {{"cpus", j["cpus"]}};
    r.cpus = int(slurm_settings().read(n, path, {}).at("cpus"));
  } else if (top) {
    r.cpus = int(slurm_settings().find("cpus")->default_value);
  }
  return r;
}

void check_fields(const json& j, const std::string& path, const std::vector<std::string>& allowed) {
  if (!j.is_object()) throw SettingError(path, "must be an object (got " + show_json(j) + ")");
  for (auto it = j.begin(); it != j.end(); ++it)
    if (std::find(allowed.begin(), allowed.end(), it.key()) == allowed.end())
      throw SettingError(field(path, it.key()),
                         "unknown field (expected one of " + join_names(allowed) + ")");
}

}  // namespace

const SettingTable& slurm_settings() {
  using T = Setting::Type;
  static const SettingTable t(
      "slurm",
      {{"cpus", T::kInt, 1, 1024, 1, {}, "CPUs of each stage's job (--cpus-per-task), its threads"},
       {"requeue_before_limit",
        T::kInt,
        0,
        86400,
        120,
        {},
        "seconds before the time limit at which a job checkpoints and requeues itself "
        "(--signal=B:USR1@N); 0: the limit fails the stage"},
       {"poll_seconds", T::kNumber, 0.2, 600, 2, {}, "how often the controller polls squeue"},
       {"grace_seconds",
        T::kNumber,
        0,
        3600,
        10,
        {},
        "how long a job Slurm says ended may take to show its status file (NFS caching)"}});
  return t;
}

ExecutorChoice read_executor(const json& j, const std::string& path) {
  ExecutorChoice c;
  std::vector<std::string> allowed = kStringFields;
  for (const auto& n : slurm_settings().names()) allowed.push_back(n);
  allowed.push_back("sbatch_args");
  allowed.push_back("stages");
  check_fields(j, path, allowed);
  if (j.contains("kind")) {
    c.kind = read_string(j["kind"], field(path, "kind"), std::regex("local|slurm"),
                         "an executor (expected local, slurm)");
  }
  if (c.kind == "local") {
    for (auto it = j.begin(); it != j.end(); ++it)
      if (it.key() != "kind")
        throw SettingError(field(path, it.key()), "only for \"kind\": \"slurm\"");
    return c;
  }
  SlurmOptions& o = c.slurm;
  o.defaults = read_resources(j, path, true);
  if (j.contains("account"))
    o.account = read_string(j["account"], field(path, "account"), kName, "an account name");
  json numbers = json::object();
  for (const auto& n : {"requeue_before_limit", "poll_seconds", "grace_seconds"})
    if (j.contains(n)) numbers[n] = j[n];
  const auto v = slurm_settings().read(numbers, path, slurm_settings().defaults(""));
  o.requeue_before_limit = int(v.at("requeue_before_limit"));
  o.poll_seconds = v.at("poll_seconds");
  o.grace_seconds = v.at("grace_seconds");
  if (j.contains("sbatch_args")) {
    const json& a = j["sbatch_args"];
    const std::string p = field(path, "sbatch_args");
    if (!a.is_array())
      throw SettingError(p, "must be a list of strings (got " + show_json(a) + ")");
    for (size_t i = 0; i < a.size(); ++i) {
      const std::string pi = p + "[" + std::to_string(i) + "]";
      if (!a[i].is_string() || a[i].get<std::string>().rfind("-", 0) != 0)
        throw SettingError(
            pi, "must be an sbatch option like \"--qos=normal\" (got " + show_json(a[i]) + ")");
      o.extra_args.push_back(a[i]);
    }
  }
  if (j.contains("stages")) {
    const std::string p = field(path, "stages");
    const json& s = j["stages"];
    if (!s.is_object()) throw SettingError(p, "must be an object (got " + show_json(s) + ")");
    for (auto it = s.begin(); it != s.end(); ++it) {
      const std::string pk = field(p, it.key());
      try {
        stage_code_version(it.key());
      } catch (const std::invalid_argument&) {
        throw SettingError(pk,
                           "unknown stage kind (expected dataset, vae, gw, avae, random, "
                           "policy, eval, report)");
      }
      check_fields(it.value(), pk, {"cpus", "mem", "time", "partition"});
      o.per_kind[it.key()] = read_resources(it.value(), pk, false);
    }
  }
  return c;
}

}  // namespace gwrl::experiment
