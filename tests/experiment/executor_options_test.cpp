// The executor block (experiment/executor_options.h): what it accepts, the JSON paths of
// its errors, and the sbatch arguments a stage kind's jobs get; `gwrl stage exec`'s
// KEY/HASH reference.
#include "experiment/executor_options.h"

#include <gtest/gtest.h>

#include "experiment/config.h"
#include "experiment/presets.h"
#include "experiment/stage_job.h"

using namespace gwrl;
using namespace gwrl::experiment;
using nlohmann::json;

namespace {

std::string error_of(const json& j) {
  try {
    read_executor(j, "config.executor");
  } catch (const SettingError& e) {
    return e.what();
  }
  return "";
}

bool has(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

}  // namespace

TEST(ExecutorOptions, LocalByDefault) {
  EXPECT_EQ(read_executor(json::object(), "x").kind, "local");
  EXPECT_EQ(read_executor({{"kind", "local"}}, "x").kind, "local");
}

TEST(ExecutorOptions, SlurmBlockWithPerKindResources) {
  const auto c = read_executor(json::parse(R"({
      "kind": "slurm", "partition": "cpu", "account": "lab", "time": "4:00:00", "mem": "8G",
      "cpus": 2, "sbatch_args": ["--qos=normal"], "requeue_before_limit": 300,
      "stages": {"vae": {"cpus": 16, "mem": "32G", "time": "1-00:00:00"}}})"),
                               "config.executor");
  ASSERT_EQ(c.kind, "slurm");
  EXPECT_EQ(c.slurm.defaults.cpus, 2);
  EXPECT_EQ(c.slurm.per_kind.at("vae").cpus, 16);
  EXPECT_EQ(c.slurm.requeue_before_limit, 300);
  SlurmOptions o = c.slurm;
  o.data_dir = "/shared/data";
  const auto vae = sbatch_arguments(o, "vae", "abc", "/shared/data/cache/vae-abc.partial/.job");
  EXPECT_TRUE(has(vae, "--cpus-per-task=16"));
  EXPECT_TRUE(has(vae, "--mem=32G"));
  EXPECT_TRUE(has(vae, "--time=1-00:00:00"));
  EXPECT_TRUE(has(vae, "--partition=cpu"));
  EXPECT_TRUE(has(vae, "--account=lab"));
  EXPECT_TRUE(has(vae, "--job-name=gwrl-vae-abc"));
  EXPECT_TRUE(has(vae, "--comment=gwrl /shared/data"));
  EXPECT_TRUE(has(vae, "--signal=B:USR1@300"));
  EXPECT_TRUE(has(vae, "--qos=normal"));
  const auto policy = sbatch_arguments(o, "policy", "def", "/j");
  EXPECT_TRUE(has(policy, "--cpus-per-task=2"));
  EXPECT_TRUE(has(policy, "--mem=8G"));
  EXPECT_TRUE(has(policy, "--time=4:00:00"));
}

TEST(ExecutorOptions, NoTimeLimitNoRequeueSignal) {
  auto c = read_executor({{"kind", "slurm"}}, "x");
  c.slurm.data_dir = "/d";
  for (const auto& a : sbatch_arguments(c.slurm, "eval", "h", "/j"))
    EXPECT_EQ(a.find("--signal"), std::string::npos) << a;
}

TEST(ExecutorOptions, ErrorsNameTheField) {
  EXPECT_EQ(error_of({{"kind", "pbs"}}),
            "config.executor.kind: must be one of local, slurm (got \"pbs\")");
  EXPECT_EQ(error_of({{"kind", "slurm"}, {"cpus", 0}}),
            "config.executor.cpus: must be in [1, 1024] (got 0)");
  EXPECT_EQ(error_of(json::parse(R"({"kind": "slurm", "stages": {"vae": {"cpus": 0}}})")),
            "config.executor.stages.vae.cpus: must be in [1, 1024] (got 0)");
  EXPECT_EQ(error_of(json::parse(R"({"kind": "slurm", "stages": {"gpu": {}}})")),
            "config.executor.stages.gpu: unknown field (expected one of dataset, vae, gw, avae, "
            "random, policy, eval, report)");
  EXPECT_EQ(error_of(json::parse(R"({"kind": "slurm", "stages": {"vae": {"mem": "lots"}}})")),
            "config.executor.stages.vae.mem: 'lots' is not a Slurm memory size (e.g. 8G)");
  EXPECT_EQ(error_of({{"kind", "slurm"}, {"account", 7}}),
            "config.executor.account: must be a string (got 7)");
  EXPECT_EQ(error_of({{"kind", "slurm"}, {"time", "4 hours"}}),
            "config.executor.time: '4 hours' is not a Slurm time (minutes, H:M:S or D-H:M:S)");
  EXPECT_EQ(error_of({{"kind", "slurm"}, {"sbatch_args", {"qos"}}}),
            "config.executor.sbatch_args[0]: 'qos' is not an sbatch option like \"--qos=normal\"");
  EXPECT_EQ(error_of({{"kind", "slurm"}, {"sbatch_args", "--qos=x"}}),
            "config.executor.sbatch_args: must be a list of strings (got \"--qos=x\")");
  EXPECT_EQ(error_of({{"kind", "local"}, {"partition", "cpu"}}),
            "config.executor.partition: only for \"kind\": \"slurm\"");
  EXPECT_EQ(error_of({{"nodes", 3}}).substr(0, 46),
            "config.executor.nodes: unknown field (expected");
}

// Only the fields a stage kind gives are its own; the rest are the block's.
TEST(ExecutorOptions, StageKindsOverrideOnlyWhatTheyGive) {
  const auto c = read_executor(
      json::parse(R"({"kind": "slurm", "mem": "4G", "stages": {"gw": {"time": "30"}}})"), "x");
  const SlurmResources& gw = c.slurm.per_kind.at("gw");
  EXPECT_EQ(gw.time, "30");
  EXPECT_EQ(gw.cpus, 0);
  EXPECT_EQ(gw.mem, "");
  EXPECT_EQ(c.slurm.per_kind.count("vae"), 0u);
  EXPECT_EQ(c.slurm.defaults.mem, "4G");
  EXPECT_EQ(c.slurm.defaults.cpus, 1);
  EXPECT_EQ(c.slurm.poll_seconds, 2);
}

TEST(ExecutorOptions, ExperimentConfigValidatesButDoesNotHashIt) {
  json c = preset_config("smoke");
  const std::string plain = parse_config(c).canonical();
  c["executor"] = {{"kind", "slurm"}, {"cpus", 2}};
  EXPECT_EQ(parse_config(c).canonical(), plain);
  c["executor"]["cpus"] = 0;
  try {
    parse_config(c);
    FAIL() << "accepted cpus 0";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field, "config.executor.cpus");
  }
}

TEST(StageJob, StageReferenceIsKeySlashHash) {
  EXPECT_EQ(stage_job_dir("/d", "policy/simple-shapes/gw/low/v/ppo/s0/0123456789abcdef0123"),
            "/d/cache/policy-0123456789abcdef0123.partial");
  EXPECT_EQ(stage_job_dir("/d", "report/00ff"), "/d/cache/report-00ff.partial");
  EXPECT_THROW(stage_job_dir("/d", "0123"), std::invalid_argument);
  EXPECT_THROW(stage_job_dir("/d", "vae/simple-shapes/"), std::invalid_argument);
  EXPECT_THROW(stage_job_dir("/d", "vae/../../etc"), std::invalid_argument);
  EXPECT_THROW(stage_job_dir("/d", "gpu/x/00ff"), std::invalid_argument);
}

// A job whose status says done counts only if its outputs were sealed before Slurm ended
// it: a cancel whose SIGTERM Slurm lost (sent before the job's process was tracked) ends
// the job as CANCELLED while the job goes on to seal its outputs.
TEST(SlurmLauncher, SealedOutputsCountOnlyBeforeSlurmEndedTheJob) {
  using V = SealedVerdict;
  const double end = 1797616206;  // Slurm's EndTime, a whole second
  EXPECT_EQ(sealed_verdict("COMPLETED", end, end + 5), V::kAdopt);
  EXPECT_EQ(sealed_verdict("", -1, end), V::kAdopt);                   // purged after MinJobAge
  EXPECT_EQ(sealed_verdict("RUNNING", -1, end), V::kAdopt);            // asked after the seal
  EXPECT_EQ(sealed_verdict("COMPLETING", end, end), V::kWait);         // exiting or being killed
  EXPECT_EQ(sealed_verdict("CANCELLED", end, end - 0.5), V::kAdopt);   // cancelled too late
  EXPECT_EQ(sealed_verdict("CANCELLED", end, end + 2.3), V::kReject);  // the lost signal
  EXPECT_EQ(sealed_verdict("CANCELLED", end, end + 0.2), V::kReject);  // same second: after
  EXPECT_EQ(sealed_verdict("CANCELLED", end, -1), V::kReject);         // no seal time
  EXPECT_EQ(sealed_verdict("TIMEOUT", end, end + 1), V::kReject);
  EXPECT_EQ(sealed_verdict("TIMEOUT", -1, end), V::kReject);
  EXPECT_EQ(sealed_verdict("FAILED", end, end - 3), V::kAdopt);
}
