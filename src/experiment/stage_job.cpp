// `gwrl stage exec`'s work (see stage_job.h).
#include "experiment/stage_job.h"

#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>

#include "experiment/stage_files.h"
#include "experiment/stages.h"
#include "util/subprocess.h"

namespace gwrl::experiment {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

volatile sig_atomic_t g_signal = 0;
void on_signal(int sig) { g_signal = sig; }

void install_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  for (int sig : {SIGTERM, SIGINT, SIGUSR1}) sigaction(sig, &sa, nullptr);
}

// The id the controller knows the job by: "123", or "123_4" for task 4 of array 123.
std::string job_id() {
  const char* array = std::getenv("SLURM_ARRAY_JOB_ID");
  const char* task = std::getenv("SLURM_ARRAY_TASK_ID");
  if (array && task) return std::string(array) + "_" + task;
  const char* id = std::getenv("SLURM_JOB_ID");
  return id ? id : "";
}

// "sealed_at" (epoch seconds, this node's clock) lets the controller tell outputs sealed
// before Slurm ended the job from outputs sealed after a cancel whose signal was lost
// (sealed_verdict, slurm_launcher.h).
void write_status(const fs::path& jd, const std::string& status, const std::string& error = "") {
  json j = {{"status", status}, {"error", error}, {"job_id", job_id()}};
  if (status == "done")
    j["sealed_at"] =
        std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  write_json_atomic(jd / "status.json", j);
}

// Appends metric points to metrics.jsonl, flushed about once a second and at the end,
// so that the controller imports them while the stage runs.
class MetricsFile {
 public:
  explicit MetricsFile(const fs::path& p) : out_(p, std::ios::app) {
    if (!out_) throw std::runtime_error("cannot append to " + p.string());
  }
  void add(int64_t step, std::string_view name, double value) {
    if (!std::isfinite(value)) return;  // the store keeps no non-finite points either
    std::lock_guard lk(mu_);
    out_ << json{{"step", step}, {"name", name}, {"value", value}}.dump() << "\n";
    const auto now = std::chrono::steady_clock::now();
    if (now - flushed_ > std::chrono::seconds(1)) {
      out_.flush();
      flushed_ = now;
    }
  }
  void flush() {
    std::lock_guard lk(mu_);
    out_.flush();
  }

 private:
  std::mutex mu_;
  std::ofstream out_;
  std::chrono::steady_clock::time_point flushed_;
};

}  // namespace

std::string stage_job_dir(const std::string& data_dir, const std::string& stage_ref) {
  const auto slash = stage_ref.rfind('/');
  const auto first = stage_ref.find('/');
  if (slash == std::string::npos || slash == 0 || slash + 1 == stage_ref.size())
    throw std::invalid_argument("--stage must be KEY/HASH, e.g. vae/simple-shapes/0123abcd...: '" +
                                stage_ref + "'");
  const std::string hash = stage_ref.substr(slash + 1);
  const std::string kind = stage_ref.substr(0, std::min(first, slash));
  if (hash.find_first_not_of("0123456789abcdef") != std::string::npos)
    throw std::invalid_argument("--stage: '" + hash + "' is not a stage hash");
  stage_code_version(kind);  // throws std::invalid_argument for an unknown kind
  return (fs::path(data_dir) / (stage_dir(kind, hash) + kPartialSuffix)).string();
}

int run_stage_job(const std::string& data_dir, const std::string& stage_ref,
                  const ExecutorMap& executors) {
  install_handlers();
  const fs::path partial = stage_job_dir(data_dir, stage_ref);
  const fs::path jd = partial / kJobDir;
  const json spec = read_json_file(jd / "spec.json");
  const std::string key = spec.at("key"), kind = spec.at("kind"), hash = spec.at("hash");
  if (key + "/" + hash != stage_ref)
    throw std::runtime_error(jd.string() + "/spec.json is stage " + key + "/" + hash + ", not " +
                             stage_ref);
  write_status(jd, "running");
  try {
    auto ex = executors.find(kind);
    if (ex == executors.end())
      throw std::runtime_error("no executor for stage kind '" + kind + "'");
    StageContext ctx;
    ctx.key = key;
    ctx.kind = kind;
    ctx.hash = hash;
    ctx.config = spec.at("config");
    for (const auto& [role, rel] : spec.at("inputs").items())
      ctx.inputs[role] = (fs::path(data_dir) / rel.get<std::string>()).string();
    for (const auto& [role, c] : spec.at("input_configs").items()) ctx.input_configs[role] = c;
    ctx.out_dir = partial.string();
    ctx.threads = std::max(1, spec.value("threads", 1));
    if (const char* cpus = std::getenv("SLURM_CPUS_PER_TASK"))
      ctx.threads = std::max(1, std::atoi(cpus));
    auto metrics = std::make_shared<MetricsFile>(jd / "metrics.jsonl");
    ctx.metrics = [metrics](int64_t step, std::string_view name, double v) {
      metrics->add(step, name, v);
    };
    auto last = std::make_shared<std::chrono::steady_clock::time_point>();
    ctx.progress = [jd, last](double f) {
      const auto now = std::chrono::steady_clock::now();
      if (now - *last < std::chrono::seconds(1) && f < 1.0) return;
      *last = now;
      write_text_atomic(jd / "progress", std::to_string(std::clamp(f, 0.0, 1.0)) + "\n");
    };
    ctx.cancelled = [] { return g_signal != 0; };
    ex->second(ctx);
    ctx.check_cancelled();
    metrics->flush();
    seal_stage_dir(partial, key, kind, hash, ctx.results);
    write_status(jd, "done");
    return 0;
  } catch (const StageCancelled&) {
    if (g_signal == SIGUSR1 && !job_id().empty()) {
      // Near the time limit: the stage checkpointed where it stopped, in its partial
      // directory; the job goes back to the queue and its next run resumes from there.
      write_status(jd, "requeued", "requeued before the time limit");
      // The requeue makes Slurm end this run with SIGTERM to all its processes, scontrol
      // among them, possibly before scontrol has read the reply; ignored here (and so in
      // the child, which inherits SIG_IGN across exec), it cannot turn a done requeue into
      // a failure.
      signal(SIGTERM, SIG_IGN);
      const auto r = run_command({"scontrol", "requeue", job_id()});
      if (r.ok()) return 0;
      write_status(jd, "failed", "the time limit is near and scontrol requeue failed: " + r.err);
      return 1;
    }
    write_status(jd, "cancelled", std::string("stopped by signal ") + std::to_string(g_signal));
    return 130;
  } catch (const std::exception& e) {
    write_status(jd, "failed", e.what());
    std::fprintf(stderr, "gwrl stage exec: %s: %s\n", key.c_str(), e.what());
    return 1;
  }
}

}  // namespace gwrl::experiment
