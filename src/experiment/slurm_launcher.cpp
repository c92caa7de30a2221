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

#include "experiment/metrics_import.h"
#include "experiment/results.h"
#include "experiment/slurm_queue.h"
#include "experiment/stage_files.h"
#include "store/run_store.h"
#include "store/sha256.h"
#include "util/subprocess.h"

namespace gwrl::experiment {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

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
    // Absolute: the job's output path and script must not depend on its working directory.
    const fs::path jd = fs::absolute(ctx.out_dir) / kJobDir;
    fs::create_directories(jd);
    std::string job = live_job(ctx, jd);
    if (!job.empty()) {
      std::fprintf(stderr, "gwrl: %s: re-attached to slurm job %s\n", ctx.key.c_str(), job.c_str());
      write_text_atomic(jd / "job_id", job + "\n");
    } else if (auto out = finished_unwatched(ctx, jd)) {
      std::fprintf(stderr, "gwrl: %s: adopting the output of slurm job %s\n", ctx.key.c_str(),
                   first_line(read_text(jd / "job_id")).c_str());
      // The metrics it wrote while no controller watched (from where the last one stopped).
      MetricsImporter(jd, ctx.metrics, ctx.flush_metrics).import();
      return *out;
    } else {
      job = submit(ctx, jd);
    }
    return watch(ctx, jd, job, user_cancelled, job_state);
  }

 private:
  struct Member {  // a stage waiting to be submitted in a job array
    std::string key, kind, hash;
    fs::path jd;
  };
  struct Batch {  // the stages of one kind gathered for one array
    std::vector<Member> members;
    std::vector<std::string> ids;  // per member, once submitted
    std::string error;
    bool submitted = false;
  };

  // A queued or running job of this stage: the one its job_id file names, one by the
  // stage's own name (submitted just before a controller died), or its task of a live
  // array whose stage list names it.
  std::string live_job(const StageContext& ctx, const fs::path& jd) {
    const auto jobs = queue_.snapshot();
    auto live = [&](const std::string& id) {
      const auto it = jobs.find(id);
      return it != jobs.end() && !terminal_state(it->second.state);
    };
    const std::string recorded = first_line(read_text(jd / "job_id"));
    if (!recorded.empty() && live(recorded)) return recorded;
    const std::string single = "gwrl-" + ctx.kind + "-" + ctx.hash;
    const std::string array_prefix = "gwrl-" + ctx.kind + "-array-";
    std::map<std::string, std::string> arrays;  // name -> array job id
    for (const auto& [id, j] : jobs) {
      if (terminal_state(j.state)) continue;
      if (j.name == single) return id;
      if (j.name.rfind(array_prefix, 0) == 0) arrays[j.name] = id.substr(0, id.find('_'));
    }
    for (const auto& [name, array_id] : arrays) {
      const int task = array_task_of(name, ctx.key + "/" + ctx.hash);
      const std::string id = array_id + "_" + std::to_string(task);
      if (task >= 0 && live(id)) return id;
    }
    return "";
  }

  fs::path arrays_dir() const { return fs::path(o_.data_dir) / "slurm"; }

  // The task of array `name` that runs stage `ref` (its line in the array's stage list).
  int array_task_of(const std::string& name, const std::string& ref) const {
    std::ifstream in(arrays_dir() / (name + ".stages"));
    std::string line;
    for (int i = 0; std::getline(in, line); ++i)
      if (line == ref) return i;
    return -1;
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

  // Writes the stage's spec and submits it: as a task of a job array with the other stages
  // of its kind that become ready within array_window seconds, or as a job of its own.
  std::string submit(const StageContext& ctx, const fs::path& jd) {
    json inputs = json::object();
    for (const auto& [role, dir] : ctx.inputs)
      inputs[role] = fs::absolute(dir).lexically_relative(o_.data_dir).string();
    write_json_atomic(jd / "spec.json", {{"key", ctx.key},
                                         {"kind", ctx.kind},
                                         {"hash", ctx.hash},
                                         {"config", ctx.config},
                                         {"inputs", inputs},
                                         {"input_configs", ctx.input_configs},
                                         {"threads", stage_resources(o_, ctx.kind).cpus}});
    for (const char* stale : {"status.json", "progress"}) fs::remove(jd / stale);
    const Member m{ctx.key, ctx.kind, ctx.hash, jd};
    if (o_.array_window > 0 && array_kind(ctx.kind)) return submit_gathered(m);
    return submit_single(m);
  }

  // The first stage of a kind opens a batch and, array_window seconds later, submits every
  // stage that joined it meanwhile (one array, or a single job if it stayed alone).
  std::string submit_gathered(const Member& m) {
    std::unique_lock lk(batch_mu_);
    auto& open = open_[m.kind];
    const bool leader = !open;
    if (leader) open = std::make_shared<Batch>();
    const std::shared_ptr<Batch> batch = open;
    const size_t index = batch->members.size();
    batch->members.push_back(m);
    if (batch->members.size() >= kMaxArrayTasks) open_.erase(m.kind);  // full: the next opens one
    if (leader) {
      const auto until =
          std::chrono::steady_clock::now() + std::chrono::duration<double>(o_.array_window);
      while (std::chrono::steady_clock::now() < until) batch_cv_.wait_until(lk, until);
      if (auto it = open_.find(m.kind); it != open_.end() && it->second == batch) open_.erase(it);
      const std::vector<Member> members = batch->members;
      lk.unlock();
      std::vector<std::string> ids;
      std::string error;
      try {
        ids = members.size() == 1 ? std::vector<std::string>{submit_single(members[0])}
                                  : submit_array(members);
      } catch (const std::exception& e) {
        error = e.what();
      }
      lk.lock();
      batch->ids = std::move(ids);
      batch->error = error;
      batch->submitted = true;
      batch_cv_.notify_all();
    } else {
      batch_cv_.wait(lk, [&] { return batch->submitted; });
    }
    if (!batch->error.empty()) throw std::runtime_error(batch->error);
    return batch->ids.at(index);
  }

  std::string sbatch(std::vector<std::string> args, const fs::path& script) {
    args.insert(args.begin(), {"sbatch", "--parsable"});
    args.push_back(script.string());
    const auto r = run_command(args);
    if (!r.ok())
      throw std::runtime_error("sbatch failed (exit " + std::to_string(r.exit_code) +
                               "): " + first_line(r.err.empty() ? r.out : r.err));
    const std::string id = first_line(r.out).substr(0, first_line(r.out).find(';'));
    if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
      throw std::runtime_error("sbatch printed no job id: " + r.out);
    return id;
  }

  static void record_submission(const fs::path& jd, const std::string& id) {
    write_text_atomic(jd / "job_id", id + "\n");
    std::ofstream(jd / "submissions", std::ios::app)
        << id << " " << int64_t(store::now_seconds()) << "\n";
  }

  std::string exec_line(const std::string& stage_ref) const {
    return "exec " + shell_quote(o_.gwrl_binary) + " stage exec --data " +
           shell_quote(o_.data_dir) + " --stage " + stage_ref + "\n";
  }

  std::string submit_single(const Member& m) {
    write_text_atomic(m.jd / "job.sh",
                      "#!/bin/sh\n# a gwrl stage as a Slurm job (written by its controller)\n" +
                          exec_line(shell_quote(m.key + "/" + m.hash)));
    const std::string id =
        sbatch(sbatch_arguments(o_, m.kind, m.hash, m.jd.string()), m.jd / "job.sh");
    record_submission(m.jd, id);
    std::fprintf(stderr, "gwrl: %s: submitted slurm job %s\n", m.key.c_str(), id.c_str());
    return id;
  }

  // One sbatch --array for stages of one kind: DATA/slurm/<name>.stages lists them (task i
  // runs line i + 1; a restarted controller finds its stages' tasks there), <name>.sh maps
  // the task id to the stage and sends the stage's output to its own .job/ directory.
  std::vector<std::string> submit_array(const std::vector<Member>& members) {
    std::string refs;
    for (const auto& m : members) refs += m.key + "/" + m.hash + "\n";
    const std::string name =
        "gwrl-" + members[0].kind + "-array-" + store::sha256_hex(refs).substr(0, 16);
    fs::create_directories(arrays_dir());
    write_text_atomic(arrays_dir() / (name + ".stages"), refs);
    std::string script =
        "#!/bin/sh\n# gwrl stages as a Slurm job array (written by its controller): task i "
        "runs line i + 1 of " +
        name + ".stages\ncase \"$SLURM_ARRAY_TASK_ID\" in\n";
    for (size_t i = 0; i < members.size(); ++i)
      script += std::to_string(i) + ") ref=" + shell_quote(members[i].key + "/" + members[i].hash) +
                " jd=" + shell_quote(members[i].jd.string()) + " ;;\n";
    script +=
        "*) echo \"no stage for array task $SLURM_ARRAY_TASK_ID\" >&2; exit 1 ;;\nesac\n"
        "exec >>\"$jd/slurm-${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}.out\" 2>&1\n" +
        exec_line("\"$ref\"");
    write_text_atomic(arrays_dir() / (name + ".sh"), script);
    const std::string array_id =
        sbatch(sbatch_array_arguments(o_, members[0].kind, name, int(members.size()),
                                      arrays_dir().string()),
               arrays_dir() / (name + ".sh"));
    std::vector<std::string> ids;
    for (size_t i = 0; i < members.size(); ++i) {
      ids.push_back(array_id + "_" + std::to_string(i));
      record_submission(members[i].jd, ids.back());
      std::fprintf(stderr, "gwrl: %s: submitted slurm job %s (array of %zu)\n",
                   members[i].key.c_str(), ids.back().c_str(), members.size());
    }
    return ids;
  }

  StageOutput watch(StageContext& ctx, const fs::path& jd, const std::string& job,
                    const std::function<bool()>& user_cancelled, const JobStateSink& job_state) {
    MetricsImporter metrics(jd, ctx.metrics, ctx.flush_metrics);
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
        if ((terminal_state(state) && status == "cancelled") || now - ended_at > o_.grace_seconds) {
          const SlurmJob* j = it == jobs.end() ? nullptr : &it->second;
          if (!j && removed_while_pending(job, shown)) job_state("slurm " + job + " CANCELLED");
          throw std::runtime_error(describe_end(job, j, shown));
        }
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

  // scancel of a pending array task removes it from its array's record: Slurm keeps no
  // trace of it, where a cancelled job or started task stays listed as CANCELLED.
  static bool removed_while_pending(const std::string& job, const std::string& last_state) {
    return last_state == "PENDING" && job.find('_') != std::string::npos;
  }

  // last_state: what squeue said of the job when it still listed it.
  static std::string describe_end(const std::string& job, const SlurmJob* j,
                                  const std::string& last_state = "") {
    if (!j && removed_while_pending(job, last_state))
      return "slurm job " + job + " CANCELLED (removed from the queue before it started)";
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
  std::mutex batch_mu_;
  std::condition_variable batch_cv_;
  std::map<std::string, std::shared_ptr<Batch>> open_;  // stage kind -> the batch gathering
};

}  // namespace

namespace {

// What every job of a stage kind gets: its name, comment, output and resources.
std::vector<std::string> job_arguments(const SlurmOptions& o, const std::string& kind,
                                       const std::string& name, const std::string& output) {
  const SlurmResources r = stage_resources(o, kind);
  std::vector<std::string> a = {"--job-name=" + name,
                                "--comment=gwrl " + o.data_dir,
                                "--output=" + output,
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

}  // namespace

std::vector<std::string> sbatch_arguments(const SlurmOptions& o, const std::string& kind,
                                          const std::string& hash, const std::string& job_dir) {
  return job_arguments(o, kind, "gwrl-" + kind + "-" + hash, job_dir + "/slurm-%j.out");
}

std::vector<std::string> sbatch_array_arguments(const SlurmOptions& o, const std::string& kind,
                                                const std::string& name, int tasks,
                                                const std::string& dir) {
  auto a = job_arguments(o, kind, name, dir + "/" + name + "-%a.out");
  std::string spec = "--array=0-" + std::to_string(tasks - 1);
  if (o.array_throttle > 0) spec += "%" + std::to_string(o.array_throttle);
  a.insert(a.begin() + 1, spec);
  return a;
}

bool array_kind(const std::string& kind) { return kind == "policy" || kind == "eval"; }

SealedVerdict sealed_verdict(const std::string& state, double end_time, double sealed_at) {
  if (state.empty() || state == "COMPLETED") return SealedVerdict::kAdopt;
  if (state == "COMPLETING") return SealedVerdict::kWait;
  if (!terminal_state(state)) return SealedVerdict::kAdopt;
  return sealed_at >= 0 && end_time >= 0 && sealed_at < end_time ? SealedVerdict::kAdopt
                                                                 : SealedVerdict::kReject;
}

namespace {

// The first of the tools the launcher runs that is not in PATH, or null.
const char* missing_slurm_tool() {
  for (const char* tool : {"sbatch", "squeue", "scancel"})
    if (!in_path(tool)) return tool;
  return nullptr;
}

}  // namespace

bool slurm_tools_found() { return missing_slurm_tool() == nullptr; }

std::shared_ptr<StageLauncher> make_slurm_launcher(SlurmOptions o) {
  if (const char* tool = missing_slurm_tool())
    throw std::runtime_error(std::string("--executor slurm: ") + tool +
                             " is not in PATH (is this a Slurm login node?)");
  if (o.data_dir.empty()) throw std::invalid_argument("slurm launcher: no data directory");
  o.data_dir = fs::absolute(o.data_dir).lexically_normal().string();
  while (o.data_dir.size() > 1 && o.data_dir.back() == '/') o.data_dir.pop_back();
  if (o.gwrl_binary.empty()) o.gwrl_binary = this_executable();
  return std::make_shared<SlurmLauncher>(std::move(o));
}

}  // namespace gwrl::experiment
