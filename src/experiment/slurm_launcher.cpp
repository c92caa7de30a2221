// The Slurm stage launcher (see slurm_launcher.h): sbatch, squeue and scancel through
// run_command; one squeue call per poll interval serves every stage being watched.
#include "experiment/slurm_launcher.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "experiment/results.h"
#include "experiment/stage_files.h"
#include "store/run_store.h"
#include "util/subprocess.h"

namespace gwrl::experiment {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct SlurmJob {
  std::string id, name, state, reason, end, comment;
};

// squeue's EndTime ("2026-12-18T17:50:06", the client's local time) -> epoch seconds;
// -1 for "N/A", "Unknown" or anything else.
double end_epoch(const std::string& s) {
  std::tm tm{};
  if (sscanf(s.c_str(), "%d-%d-%dT%d:%d:%d", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour,
             &tm.tm_min, &tm.tm_sec) != 6)
    return -1;
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  tm.tm_isdst = -1;
  const std::time_t t = std::mktime(&tm);
  return t == std::time_t(-1) ? -1 : double(t);
}

// Job states after which the job will not run again (squeue's long names).
bool terminal_state(const std::string& s) {
  static const std::set<std::string> t = {"COMPLETED", "CANCELLED",     "FAILED",    "TIMEOUT",
                                          "NODE_FAIL", "OUT_OF_MEMORY", "BOOT_FAIL", "DEADLINE",
                                          "REVOKED",   "SPECIAL_EXIT"};
  return t.count(s) > 0;
}

std::string first_line(const std::string& s) {
  const auto end = s.find('\n');
  return end == std::string::npos ? s : s.substr(0, end);
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string this_executable() {
  std::error_code ec;
  const auto p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("gwrl") : p.string();
}

// The general resources with the stage kind's overrides.
SlurmResources stage_resources(const SlurmOptions& o, const std::string& kind) {
  SlurmResources r = o.defaults;
  if (auto it = o.per_kind.find(kind); it != o.per_kind.end()) {
    if (it->second.cpus > 0) r.cpus = it->second.cpus;
    if (!it->second.mem.empty()) r.mem = it->second.mem;
    if (!it->second.time.empty()) r.time = it->second.time;
    if (!it->second.partition.empty()) r.partition = it->second.partition;
  }
  if (r.cpus < 1) r.cpus = 1;
  return r;
}

// The jobs of this user that carry this data directory's comment, from one squeue call
// at most every `interval` seconds, shared by every thread watching a stage.
class SlurmQueue {
 public:
  SlurmQueue(std::string comment, double interval)
      : comment_(std::move(comment)), interval_(interval) {}

  std::map<std::string, SlurmJob> snapshot(bool fresh = false) {
    std::lock_guard lk(mu_);
    const auto now = std::chrono::steady_clock::now();
    if (fresh || !valid_ || now - taken_ > std::chrono::duration<double>(interval_)) refresh(now);
    return jobs_;
  }

 private:
  void refresh(std::chrono::steady_clock::time_point now) {
    // %i id, %j name, %T state, %r reason, %e end time, %k comment (last: it may hold
    // '|'); --states=all keeps ended jobs (for MinJobAge) so that their end is seen.
    const auto r =
        run_command({"squeue", "--me", "--states=all", "--noheader", "--format=%i|%j|%T|%r|%e|%k"});
    if (!r.ok()) {
      // A busy or restarting slurmctld: keep the last view; the next poll retries.
      std::fprintf(stderr, "gwrl: squeue failed (%d): %s\n", r.exit_code,
                   first_line(r.err).c_str());
      return;
    }
    std::map<std::string, SlurmJob> jobs;
    std::istringstream lines(r.out);
    std::string line;
    while (std::getline(lines, line)) {
      std::vector<std::string> f;
      std::istringstream fields(line);
      std::string x;
      while (std::getline(fields, x, '|')) f.push_back(x);
      if (f.size() < 6) continue;
      std::string comment = f[5];
      for (size_t i = 6; i < f.size(); ++i) comment += "|" + f[i];
      if (comment != comment_) continue;
      jobs[f[0]] = {f[0], f[1], f[2], f[3], f[4], comment};
    }
    jobs_ = std::move(jobs);
    taken_ = now;
    valid_ = true;
  }

  const std::string comment_;
  const double interval_;
  std::mutex mu_;
  std::map<std::string, SlurmJob> jobs_;
  std::chrono::steady_clock::time_point taken_;
  bool valid_ = false;
};

// Moves the new complete lines of metrics.jsonl into the run store's sink.
class MetricsImporter {
 public:
  MetricsImporter(fs::path job_dir, MetricsSink sink)
      : dir_(std::move(job_dir)), sink_(std::move(sink)) {
    std::ifstream in(dir_ / "imported");
    in >> offset_;
  }
  void import() {
    std::ifstream in(dir_ / "metrics.jsonl", std::ios::binary);
    if (!in) return;
    in.seekg(std::streamoff(offset_));
    std::string line;
    int64_t pos = offset_;
    while (std::getline(in, line)) {
      if (in.eof()) break;  // a line still being written
      pos += int64_t(line.size()) + 1;
      try {
        const json m = json::parse(line);
        sink_(m.at("step").get<int64_t>(), m.at("name").get<std::string>(),
              m.at("value").get<double>());
      } catch (const json::exception&) {
        // a damaged line costs one point, never the stage
      }
    }
    if (pos != offset_) {
      offset_ = pos;
      write_text_atomic(dir_ / "imported", std::to_string(offset_) + "\n");
    }
  }

 private:
  fs::path dir_;
  MetricsSink sink_;
  int64_t offset_ = 0;
};

std::optional<json> read_status(const fs::path& job_dir) {
  const fs::path p = job_dir / "status.json";
  if (!fs::exists(p)) return std::nullopt;
  try {
    return read_json_file(p);
  } catch (const std::exception&) {
    return std::nullopt;  // being replaced; the next poll reads it
  }
}

class SlurmLauncher : public StageLauncher {
 public:
  explicit SlurmLauncher(SlurmOptions o)
      : o_(std::move(o)), queue_("gwrl " + o_.data_dir, o_.poll_seconds) {}

  std::string name() const override { return "slurm"; }

  StageOutput run(StageContext& ctx, const std::function<bool()>& user_cancelled,
                  const JobStateSink& job_state) override {
    const fs::path partial = ctx.out_dir;
    const fs::path jd = partial / kJobDir;
    fs::create_directories(jd);
    const std::string job_name = "gwrl-" + ctx.kind + "-" + ctx.hash;
    std::string job = live_job(job_name);
    if (!job.empty()) {
      std::fprintf(stderr, "gwrl: %s: re-attached to slurm job %s\n", ctx.key.c_str(), job.c_str());
      write_text_atomic(jd / "job_id", job + "\n");
    } else if (auto out = finished_unwatched(ctx, jd)) {
      std::fprintf(stderr, "gwrl: %s: adopting the output of slurm job %s\n", ctx.key.c_str(),
                   read_text(jd / "job_id").c_str());
      return *out;
    } else {
      job = submit(ctx, jd);
    }
    return watch(ctx, jd, job, user_cancelled, job_state);
  }

 private:
  // A queued or running job of this stage (by name and this data directory's comment).
  std::string live_job(const std::string& job_name) {
    for (const auto& [id, j] : queue_.snapshot(true))
      if (j.name == job_name && !terminal_state(j.state)) return id;
    return "";
  }

  // A job that finished (sealed status done) while no controller watched it, and whose
  // outputs were sealed before Slurm ended it (sealed_verdict).
  std::optional<StageOutput> finished_unwatched(const StageContext& ctx, const fs::path& jd) {
    const auto st = read_status(jd);
    if (!st || st->value("status", "") != "done") return std::nullopt;
    const std::string job = st->value("job_id", "");
    const auto jobs = queue_.snapshot(true);
    const auto it = jobs.find(job);
    const SlurmJob* j = it == jobs.end() ? nullptr : &it->second;
    if (verdict(*st, j) != SealedVerdict::kAdopt) {
      std::fprintf(stderr, "gwrl: %s: %s after sealing its outputs; running it again\n",
                   ctx.key.c_str(), describe_end(job, j).c_str());
      return std::nullopt;
    }
    try {
      return sealed_output(ctx, jd.parent_path());
    } catch (const std::exception&) {
      return std::nullopt;
    }
  }

  static StageOutput sealed_output(const StageContext& ctx, const fs::path& dir) {
    StageOutput out;
    out.manifest = read_json_file(dir / "manifest.json");
    if (out.manifest.value("hash", "") != ctx.hash || !manifest_intact(dir, out.manifest))
      throw std::runtime_error(dir.string() + " does not match its manifest");
    if (fs::exists(dir / "results.json"))
      out.results = result_rows_from_json(read_json_file(dir / "results.json"));
    return out;
  }

  std::string submit(const StageContext& ctx, const fs::path& jd) {
    const SlurmResources res = stage_resources(o_, ctx.kind);
    json inputs = json::object();
    for (const auto& [role, dir] : ctx.inputs)
      inputs[role] = fs::absolute(dir).lexically_relative(o_.data_dir).string();
    write_json_atomic(jd / "spec.json", {{"key", ctx.key},
                                         {"kind", ctx.kind},
                                         {"hash", ctx.hash},
                                         {"config", ctx.config},
                                         {"inputs", inputs},
                                         {"input_configs", ctx.input_configs},
                                         {"threads", res.cpus}});
    const std::string stage_ref = ctx.key + "/" + ctx.hash;
    write_text_atomic(
        jd / "job.sh",
        "#!/bin/sh\n# a gwrl stage as a Slurm job (written by its controller)\nexec " +
            shell_quote(o_.gwrl_binary) + " stage exec --data " + shell_quote(o_.data_dir) +
            " --stage " + shell_quote(stage_ref) + "\n");
    for (const char* stale : {"status.json", "progress"}) fs::remove(jd / stale);
    std::vector<std::string> argv = {"sbatch", "--parsable"};
    for (auto& a : sbatch_arguments(o_, ctx.kind, ctx.hash, jd.string())) argv.push_back(a);
    argv.push_back((jd / "job.sh").string());
    const auto r = run_command(argv);
    if (!r.ok())
      throw std::runtime_error("sbatch failed (exit " + std::to_string(r.exit_code) +
                               "): " + first_line(r.err.empty() ? r.out : r.err));
    const std::string id = first_line(r.out).substr(0, first_line(r.out).find(';'));
    if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
      throw std::runtime_error("sbatch printed no job id: " + r.out);
    write_text_atomic(jd / "job_id", id + "\n");
    std::ofstream(jd / "submissions", std::ios::app)
        << id << " " << int64_t(store::now_seconds()) << "\n";
    std::fprintf(stderr, "gwrl: %s: submitted slurm job %s\n", ctx.key.c_str(), id.c_str());
    return id;
  }

  StageOutput watch(StageContext& ctx, const fs::path& jd, const std::string& job,
                    const std::function<bool()>& user_cancelled, const JobStateSink& job_state) {
    MetricsImporter metrics(jd, ctx.metrics);
    std::string shown;
    double ended_at = -1;  // when Slurm first said the job ended without a status file
    while (true) {
      if (user_cancelled()) {
        run_command({"scancel", job});
        job_state("slurm " + job + " CANCELLED");
        throw StageCancelled();
      }
      if (ctx.cancelled()) throw StageCancelled();  // this controller stops; the job goes on
      metrics.import();
      if (fs::exists(jd / "progress")) {
        try {
          ctx.progress(std::stod(read_text(jd / "progress")));
        } catch (const std::exception&) {
        }
      }
      const auto st = read_status(jd);
      const bool ours = st && st->value("job_id", "") == job;
      const std::string status = ours ? st->value("status", "") : "";
      if (status == "done") {
        // Slurm's view after the status was read: a cancel whose signal was lost leaves a
        // job that sealed its outputs although Slurm ended it (sealed_verdict).
        const auto now = queue_.snapshot(true);
        const auto it = now.find(job);
        const SlurmJob* j = it == now.end() ? nullptr : &it->second;
        const SealedVerdict v = verdict(*st, j);
        if (v == SealedVerdict::kAdopt) {
          metrics.import();
          job_state("slurm " + job + " COMPLETED");
          return sealed_output(ctx, jd.parent_path());
        }
        if (v == SealedVerdict::kReject) {
          job_state("slurm " + job + " " + j->state);
          throw std::runtime_error(describe_end(job, j) +
                                   " (its outputs were sealed after that, so they are not used)");
        }
      }
      if (status == "failed") {
        job_state("slurm " + job + " FAILED");
        throw std::runtime_error("slurm job " + job + " failed: " + st->value("error", ""));
      }
      const auto jobs = queue_.snapshot();
      const auto it = jobs.find(job);
      const std::string state = it == jobs.end() ? "" : it->second.state;
      if (!state.empty() && state != shown) {
        shown = state;
        job_state("slurm " + job + " " + state);
      }
      if (state.empty() || terminal_state(state)) {
        const double now = store::now_seconds();
        if (ended_at < 0) ended_at = now;
        // A job ended by Slurm (scancel, time limit, node failure) writes no status, or
        // "cancelled" on its SIGTERM; a finished one's status may reach this node late.
        if ((terminal_state(state) && status == "cancelled") || now - ended_at > o_.grace_seconds)
          throw std::runtime_error(describe_end(job, it == jobs.end() ? nullptr : &it->second));
      } else {
        ended_at = -1;
      }
      sleep_polling(user_cancelled, ctx);
    }
  }

  static SealedVerdict verdict(const json& status, const SlurmJob* j) {
    return sealed_verdict(j ? j->state : "", j ? end_epoch(j->end) : -1,
                          status.value("sealed_at", -1.0));
  }

  static std::string describe_end(const std::string& job, const SlurmJob* j) {
    if (!j) return "slurm job " + job + " is no longer known to Slurm and left no status";
    std::string s = "slurm job " + job + " " + j->state;
    if (!j->reason.empty() && j->reason != "None") s += " (" + j->reason + ")";
    return s;
  }

  void sleep_polling(const std::function<bool()>& user_cancelled, const StageContext& ctx) {
    const auto until =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(o_.poll_seconds);
    while (std::chrono::steady_clock::now() < until && !user_cancelled() && !ctx.cancelled())
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }

  SlurmOptions o_;
  SlurmQueue queue_;
};

}  // namespace

std::vector<std::string> sbatch_arguments(const SlurmOptions& o, const std::string& kind,
                                          const std::string& hash, const std::string& job_dir) {
  const SlurmResources r = stage_resources(o, kind);
  std::vector<std::string> a = {"--job-name=gwrl-" + kind + "-" + hash,
                                "--comment=gwrl " + o.data_dir,
                                "--output=" + job_dir + "/slurm-%j.out",
                                "--open-mode=append",
                                "--chdir=" + o.data_dir,
                                "--cpus-per-task=" + std::to_string(r.cpus),
                                "--nodes=1",
                                "--ntasks=1"};
  if (!r.partition.empty()) a.push_back("--partition=" + r.partition);
  if (!r.mem.empty()) a.push_back("--mem=" + r.mem);
  if (!r.time.empty()) a.push_back("--time=" + r.time);
  if (!o.account.empty()) a.push_back("--account=" + o.account);
  if (!r.time.empty() && o.requeue_before_limit > 0)
    a.insert(a.end(), {"--signal=B:USR1@" + std::to_string(o.requeue_before_limit), "--requeue"});
  a.insert(a.end(), o.extra_args.begin(), o.extra_args.end());
  return a;
}

SealedVerdict sealed_verdict(const std::string& state, double end_time, double sealed_at) {
  if (state.empty() || state == "COMPLETED") return SealedVerdict::kAdopt;
  if (state == "COMPLETING") return SealedVerdict::kWait;
  if (!terminal_state(state)) return SealedVerdict::kAdopt;
  return sealed_at >= 0 && end_time >= 0 && sealed_at < end_time ? SealedVerdict::kAdopt
                                                                 : SealedVerdict::kReject;
}

std::shared_ptr<StageLauncher> make_slurm_launcher(SlurmOptions o) {
  for (const char* tool : {"sbatch", "squeue", "scancel"})
    if (!in_path(tool))
      throw std::runtime_error(std::string("--executor slurm: ") + tool +
                               " is not in PATH (is this a Slurm login node?)");
  if (o.data_dir.empty()) throw std::invalid_argument("slurm launcher: no data directory");
  o.data_dir = fs::absolute(o.data_dir).lexically_normal().string();
  while (o.data_dir.size() > 1 && o.data_dir.back() == '/') o.data_dir.pop_back();
  if (o.gwrl_binary.empty()) o.gwrl_binary = this_executable();
  return std::make_shared<SlurmLauncher>(std::move(o));
}

}  // namespace gwrl::experiment
