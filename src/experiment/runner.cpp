// The stage job runner (see runner.h).
#include "experiment/runner.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "experiment/metrics_import.h"
#include "experiment/results.h"
#include "experiment/stage_files.h"
#include "experiment/stages.h"
#include "nn/memory.h"
#include "nn/threads.h"
#include "store/sha256.h"

namespace gwrl::experiment {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kStaleHeartbeat = 10.0;  // seconds without a heartbeat = owner is dead

bool finished_ok(const std::string& status) { return status == "done"; }
bool finished_bad(const std::string& status) {
  return status == "failed" || status == "blocked" || status == "cancelled";
}

std::vector<store::ArtifactRecord> artifacts_from_manifest(const json& m,
                                                           const std::string& rel_dir) {
  std::vector<store::ArtifactRecord> out;
  for (const auto& f : m.at("files")) {
    store::ArtifactRecord a;
    a.name = f.at("name");
    a.path = rel_dir + "/" + a.name;
    a.size = f.at("size");
    a.sha256 = f.at("sha256");
    out.push_back(a);
  }
  return out;
}

int hardware_cores() {
  const unsigned n = std::thread::hardware_concurrency();
  return n ? int(n) : 1;
}

}  // namespace

const std::string& StageContext::input(const std::string& role) const {
  auto it = inputs.find(role);
  if (it == inputs.end()) throw std::logic_error("stage " + key + " has no input '" + role + "'");
  return it->second;
}

bool process_alive(int64_t pid) {
  return pid > 0 && (::kill(pid_t(pid), 0) == 0 || errno == EPERM);
}

bool owned_by_another_live_process(const store::ExperimentRecord& e) {
  return e.owner_pid != 0 && e.owner_pid != getpid() && process_alive(e.owner_pid) &&
         store::now_seconds() - e.heartbeat_at < kStaleHeartbeat;
}

Runner::Runner(store::RunStore& store, RunnerOptions options)
    : store_(store), options_(std::move(options)) {
  if (options_.concurrency <= 0) options_.concurrency = hardware_cores();
  if (options_.cores <= 0) options_.cores = hardware_cores();
  fs::create_directories(fs::path(options_.data_dir) / "cache");
  for (int i = 0; i < options_.concurrency; ++i) workers_.emplace_back([this] { worker_loop(); });
  heartbeat_ = std::thread([this] { heartbeat_loop(); });
}

Runner::~Runner() { shutdown(); }

int Runner::parallel_stages(bool launched) const {
  return launched ? 0 : std::min(options_.concurrency, options_.cores);
}

void Runner::shutdown() {
  {
    std::lock_guard lk(mu_);
    if (stopping_ && workers_.empty()) return;
    stopping_ = true;
    stop_flag_ = true;
  }
  cv_.notify_all();
  for (auto& t : workers_) t.join();
  workers_.clear();
  if (heartbeat_.joinable()) heartbeat_.join();
  std::lock_guard lk(mu_);
  for (auto& [id, exp] : active_) {
    store_.set_experiment_status(id, "interrupted");
    store_.set_experiment_owner(id, 0);
  }
  active_.clear();
  cv_.notify_all();
}

void Runner::start(int64_t id, std::shared_ptr<StageLauncher> launcher) {
  auto rec = store_.experiment(id);
  if (!rec) throw std::runtime_error("no experiment " + std::to_string(id));
  std::lock_guard lk(mu_);
  if (stopping_) throw std::runtime_error("the runner is shutting down");
  if (active_.count(id)) return;
  if (owned_by_another_live_process(*rec))
    throw std::runtime_error("experiment " + std::to_string(id) + " is being run by process " +
                             std::to_string(rec->owner_pid));
  store_.set_experiment_owner(id, getpid());
  store_.reset_unfinished_stages(id, /*include_failed=*/true);
  store_.set_experiment_status(id, "running");
  auto exp = std::make_shared<Active>();
  exp->id = id;
  exp->launcher = std::move(launcher);
  if (exp->launcher && !job_watchers_) {
    // Each launched stage holds a thread that watches its job, so they get threads of
    // their own beside the `concurrency` ones that run stages here.
    job_watchers_ = true;
    for (int i = 0; i < std::max(1, options_.jobs_in_flight); ++i)
      workers_.emplace_back([this] { worker_loop(); });
  }
  exp->stages = store_.stages(id);
  for (size_t i = 0; i < exp->stages.size(); ++i) exp->index[exp->stages[i].key] = i;
  for (const auto& st : exp->stages) {
    std::vector<size_t> d;
    const json deps = json::parse(st.deps);
    for (const auto& [role, key] : deps.items()) {
      auto it = exp->index.find(key.get<std::string>());
      if (it == exp->index.end())
        throw std::runtime_error("stage " + st.key + " needs missing stage " +
                                 key.get<std::string>());
      d.push_back(it->second);
    }
    exp->deps.push_back(d);
  }
  // A start is a fresh attempt: an input found damaged again after its recompute (which
  // failed its reader) gets one recompute again, as it would in a new process. Entries
  // still waiting for their recompute (false) belong to a run in progress and stay.
  for (const auto& st : exp->stages) {
    const auto it = damaged_.find(st.hash);
    if (it != damaged_.end() && it->second) damaged_.erase(it);
  }
  active_[id] = exp;
  maybe_finish(exp);  // an experiment with nothing left to do ends at once
  cv_.notify_all();
}

void Runner::cancel(int64_t id) {
  std::lock_guard lk(mu_);
  auto it = active_.find(id);
  if (it == active_.end()) return;
  it->second->cancel = true;
  maybe_finish(it->second);
  cv_.notify_all();
}

bool Runner::is_active(int64_t id) {
  std::lock_guard lk(mu_);
  return active_.count(id) > 0;
}

void Runner::wait(int64_t id) {
  std::unique_lock lk(mu_);
  cv_.wait(lk, [&] { return !active_.count(id); });
}

bool Runner::wait_for(int64_t id, int timeout_ms) {
  std::unique_lock lk(mu_);
  return cv_.wait_for(lk, std::chrono::milliseconds(timeout_ms),
                      [&] { return !active_.count(id); });
}

void Runner::heartbeat_loop() {
  std::unique_lock lk(mu_);
  while (!stopping_) {
    cv_.wait_for(lk, std::chrono::seconds(2));
    if (stopping_) break;
    for (auto& [id, exp] : active_) {
      try {
        store_.heartbeat(id);
      } catch (...) {
        // A busy database delays one heartbeat; the next one retries.
      }
    }
  }
}

bool Runner::update_blocked(Active& exp) {
  bool changed = false;
  for (auto& s : exp.stages) {
    if (s.status != "pending") continue;
    for (size_t d : exp.deps[size_t(&s - exp.stages.data())]) {
      const auto& dep = exp.stages[d];
      if (finished_bad(dep.status)) {
        s.status = "blocked";
        s.error = "input " + dep.key + " " + dep.status;
        store::RunStore::Completion c;
        c.status = "blocked";
        c.error = s.error;
        try {
          store_.finish_stage(s.id, 0, c);
        } catch (const std::exception&) {
          // The database keeps it pending; the next start blocks it again. An exception here
          // would end the worker thread, and the process with it.
        }
        changed = true;
        break;
      }
    }
  }
  return changed;
}

bool Runner::pick(Pick& out) {
  int best_priority = -1;
  std::vector<std::shared_ptr<Active>> exps;
  for (auto& [id, exp] : active_) exps.push_back(exp);
  for (auto& exp : exps) {
    if (exp->cancel) continue;
    while (update_blocked(*exp)) {
    }
    maybe_finish(exp);  // everything left may just have become blocked
    if (!active_.count(exp->id)) continue;
    // Stages run here take one of `concurrency` slots, launched ones one of the others.
    const bool full = exp->launcher ? running_total_ - running_here_ >= options_.jobs_in_flight
                                    : running_here_ >= options_.concurrency;
    if (full) continue;
    for (size_t i = 0; i < exp->stages.size(); ++i) {
      const auto& s = exp->stages[i];
      if (s.status != "pending" || running_hashes_.count(s.hash)) continue;
      // A damaged output is recomputed in place once no running stage reads it.
      if (damaged_.count(s.hash) && readers_[s.hash] > 0) continue;
      bool ready = true;
      for (size_t d : exp->deps[i])
        if (!finished_ok(exp->stages[d].status)) ready = false;
      if (!ready) continue;
      const int p = stage_priority(s.kind);
      if (p > best_priority) {
        best_priority = p;
        out = {exp, i};
      }
    }
  }
  return best_priority >= 0;
}

void Runner::maybe_finish(const std::shared_ptr<Active>& exp) {
  if (exp->running > 0) return;
  bool all_done = true, any_pending = false, any_failed = false;
  for (const auto& s : exp->stages) {
    all_done &= finished_ok(s.status);
    any_pending |= s.status == "pending" || s.status == "running";
    any_failed |= s.status == "failed";
  }
  if (!exp->cancel && any_pending) return;
  std::string status = all_done      ? "done"
                       : exp->cancel ? "cancelled"
                       : any_failed  ? "failed"
                                     : "failed";
  std::string error;
  if (status == "failed")
    for (const auto& s : exp->stages)
      if (s.status == "failed") {
        error = s.key + ": " + s.error;
        break;
      }
  try {
    store_.set_experiment_status(exp->id, status, error);
    store_.set_experiment_owner(exp->id, 0);
  } catch (const std::exception&) {
    // Left "running" with a heartbeat that goes stale, so the next start resumes it.
  }
  active_.erase(exp->id);
  cv_.notify_all();
}

void Runner::worker_loop() {
  std::unique_lock lk(mu_);
  while (true) {
    Pick p;
    cv_.wait(lk, [&] { return stopping_ || pick(p); });
    if (stopping_) return;
    auto& s = p.exp->stages[p.stage];
    s.status = "running";
    p.exp->running++;
    running_total_++;
    if (!p.exp->launcher) running_here_++;
    running_hashes_.insert(s.hash);
    for (size_t d : p.exp->deps[p.stage]) ++readers_[p.exp->stages[d].hash];
    lk.unlock();
    try {
      execute(p);
    } catch (const std::exception& e) {
      // A store error outside the stage's own handling (recording the start of its run):
      // the database keeps the stage pending for the next start; this process marks it
      // failed and goes on, rather than ending the worker thread and the process with it.
      lk.lock();
      auto& live = p.exp->stages[p.stage];
      live.status = "failed";
      live.error = std::string("recording the stage failed: ") + e.what();
      // The store may be what failed (a full disk), so it cannot carry the message.
      std::fprintf(stderr, "gwrl: stage %s: %s\n", live.key.c_str(), live.error.c_str());
      lk.unlock();
    }
    lk.lock();
    p.exp->running--;
    running_total_--;
    if (!p.exp->launcher) running_here_--;
    const auto& ran = p.exp->stages[p.stage];
    running_hashes_.erase(ran.hash);
    for (size_t d : p.exp->deps[p.stage]) --readers_[p.exp->stages[d].hash];
    if (damaged_.count(ran.hash) && ran.status == "done") damaged_[ran.hash] = true;
    maybe_finish(p.exp);
    cv_.notify_all();
  }
}

void Runner::fill_inputs(const Active& exp, const store::StageRecord& s, StageContext& ctx) {
  const json deps = json::parse(s.deps);
  for (const auto& [role, key] : deps.items()) {
    const auto& dep = exp.stages[exp.index.at(key.get<std::string>())];
    ctx.inputs[role] = (fs::path(options_.data_dir) / dep.dir).string();
    ctx.input_configs[role] = json::parse(dep.config);
  }
}

// A finished output for this hash: from the cache table (any experiment), or left in
// place by a run that died between renaming its directory and recording it.
bool Runner::try_reuse(const store::StageRecord& s, store::RunStore::Completion& c) {
  std::string rel = stage_dir(s.kind, s.hash);
  bool from_cache = false;
  if (auto entry = store_.cache_lookup(s.hash)) {
    rel = entry->dir;
    from_cache = true;
  }
  const fs::path dir = fs::path(options_.data_dir) / rel;
  const fs::path manifest = dir / "manifest.json";
  if (!fs::exists(manifest)) {
    if (from_cache) store_.cache_remove(s.hash);
    return false;
  }
  const json m = read_json_file(manifest);
  if (m.value("hash", "") != s.hash) return false;
  if (!manifest_intact(dir, m)) {
    std::fprintf(stderr,
                 "gwrl: %s does not match its manifest (changed or truncated); recomputing\n",
                 dir.string().c_str());
    if (from_cache) store_.cache_remove(s.hash);
    return false;
  }
  c.status = "done";
  c.cached = from_cache;
  c.dir = rel;
  c.artifacts = artifacts_from_manifest(m, rel);
  if (fs::exists(dir / "results.json"))
    c.results = result_rows_from_json(read_json_file(dir / "results.json"));
  c.cache_entry = store::CacheEntry{s.hash, s.kind, rel, 0};
  return true;
}

// Before a stage reads its inputs, each is checked against its manifest: a done stage's
// output damaged since (a checkpoint truncated, a dataset file changed) would otherwise be
// trained on silently. The damaged stage goes back to pending and is computed again
// before this one, which waits: the outputs are a cache, and a researcher expects a cache
// to heal itself, as try_reuse() does for the stage's own output; the message names the
// file. Damaged again after it was recomputed, something keeps breaking it: this stage
// then fails with the file named, rather than recompute in a loop.
bool Runner::inputs_intact(const Pick& p, const store::StageRecord& s) {
  struct Input {
    size_t index;
    store::StageRecord record;
  };
  std::vector<Input> inputs;
  {
    std::lock_guard lk(mu_);
    for (size_t d : p.exp->deps[p.stage]) inputs.push_back({d, p.exp->stages[d]});
  }
  for (const auto& in : inputs) {
    const std::string why = verifier_.mismatch(fs::path(options_.data_dir) / in.record.dir);
    std::lock_guard lk(mu_);
    if (why.empty()) {
      if (damaged_.count(in.record.hash) && damaged_[in.record.hash])
        damaged_.erase(in.record.hash);
      continue;
    }
    auto& live = p.exp->stages[p.stage];
    if (damaged_.count(in.record.hash) && damaged_[in.record.hash]) {
      live.status = "failed";
      live.error =
          "input " + in.record.key + " is damaged again after it was computed again: " + why;
      std::fprintf(stderr, "gwrl: stage %s: %s\n", s.key.c_str(), live.error.c_str());
      store::RunStore::Completion c;
      c.status = live.status;
      c.error = live.error;
      try {
        store_.finish_stage(s.id, 0, c);
      } catch (const std::exception&) {
        // the store keeps it pending; the next start checks again
      }
      return false;
    }
    std::fprintf(stderr, "gwrl: %s (input of %s) is damaged: %s; computing it again first\n",
                 in.record.key.c_str(), s.key.c_str(), why.c_str());
    damaged_.emplace(in.record.hash, false);
    p.exp->stages[in.index].status = "pending";
    live.status = "pending";
    try {
      store_.cache_remove(in.record.hash);
      store_.reopen_stage(in.record.id, "its output was damaged (" + why + "); computing it again");
    } catch (const std::exception&) {
      // the store still says done; the next start finds the damage again
    }
    return false;
  }
  return true;
}

StageOutput Runner::run_here(StageContext& ctx) {
  auto ex = options_.executors.find(ctx.kind);
  if (ex == options_.executors.end())
    throw std::runtime_error("no executor for stage kind '" + ctx.kind + "'");
  ex->second(ctx);
  ctx.check_cancelled();
  return {seal_stage_dir(ctx.out_dir, ctx.key, ctx.kind, ctx.hash, ctx.results), ctx.results};
}

StageOutput Runner::launch(const Pick& p, StageContext& ctx) {
  const int64_t stage_id = p.exp->stages[p.stage].id;  // never changes: read without mu_
  auto job_state = [this, stage_id](const std::string& job) {
    try {
      store_.set_stage_job(stage_id, job);
    } catch (const std::exception&) {
      // a state shown in the dashboard: the next change writes it again
    }
  };
  return p.exp->launcher->run(
      ctx, [exp = p.exp] { return exp->cancel.load(); }, job_state);
}

void Runner::share_cores() {
  const int n = int(stage_cores_.size());
  for (int i = 0; i < n; ++i)
    stage_cores_[i]->store(std::max(1, options_.cores / n + (i < options_.cores % n ? 1 : 0)));
}

void Runner::execute(const Pick& p) {
  store::StageRecord s;
  // Every stage running here gets an even share of the cores, changed as stages start and
  // end (share_cores): the nn kernels give the same bits whatever their thread count, so
  // this changes speed only, never a result. A launched stage's threads are its job's (the
  // launcher's resources), none of these.
  std::shared_ptr<std::atomic<int>> cores;
  {
    std::lock_guard lk(mu_);
    s = p.exp->stages[p.stage];
    if (!p.exp->launcher) {
      cores = std::make_shared<std::atomic<int>>(1);
      stage_cores_.push_back(cores);
      share_cores();
    }
  }
  struct ReleaseCores {
    Runner& r;
    std::shared_ptr<std::atomic<int>> cores;
    ~ReleaseCores() {
      if (!cores) return;
      nn::follow_num_threads(nullptr);  // this thread's kernels no longer read `cores`
      // The stage's parked buffers would hold the caches' shared limit against the stages
      // still running (nn/memory.h: each thread parks its own).
      nn::storage_release_cache();
      std::lock_guard lk(r.mu_);
      std::erase(r.stage_cores_, cores);
      r.share_cores();
    }
  } release{*this, cores};
  auto set_status = [&](const store::RunStore::Completion& c) {
    std::lock_guard lk(mu_);
    auto& live = p.exp->stages[p.stage];
    live.status = c.status;
    live.error = c.error;
    if (!c.dir.empty()) live.dir = c.dir;
  };

  store::RunStore::Completion c;
  try {
    if (try_reuse(s, c)) {
      // Output adopted from a run that died after renaming it: this recovery is a run of
      // its own, so the stage's history reads interrupted, then done.
      const int64_t run_id = c.cached ? 0 : store_.start_stage(s.id, getpid());
      store_.finish_stage(s.id, run_id, c);
      set_status(c);
      return;
    }
  } catch (const std::exception& e) {
    c = {};  // an unreadable cache entry is recomputed
  }
  if (!inputs_intact(p, s)) return;  // an input goes first, or this stage failed

  const std::string rel = stage_dir(s.kind, s.hash);
  const fs::path final_dir = fs::path(options_.data_dir) / rel;
  const fs::path partial = final_dir.string() + kPartialSuffix;
  const int64_t run_id = store_.start_stage(s.id, getpid());
  c = {};
  try {
    fs::create_directories(partial);
    StageContext ctx;
    ctx.key = s.key;
    ctx.kind = s.kind;
    ctx.hash = s.hash;
    ctx.config = json::parse(s.config);
    {
      std::lock_guard lk(mu_);
      fill_inputs(*p.exp, s, ctx);
    }
    ctx.out_dir = partial.string();
    ctx.threads = cores ? cores->load() : 0;
    ctx.threads_now = cores.get();
    ctx.metrics = store_.metrics_sink(s.id);
    if (p.exp->launcher) {
      // Imported from the job's metrics file, maybe again after a restart (metrics_import.h).
      ctx.metrics = once_per_point(store_.metric_keys(s.id), ctx.metrics);
      ctx.flush_metrics = [this] { store_.flush_metrics(); };
    }
    auto last = std::make_shared<std::chrono::steady_clock::time_point>();
    ctx.progress = [this, id = s.id, last](double f) {
      const auto now = std::chrono::steady_clock::now();
      if (now - *last < std::chrono::milliseconds(200) && f < 1.0) return;
      *last = now;
      store_.set_stage_progress(id, std::clamp(f, 0.0, 1.0));
    };
    ctx.cancelled = [this, exp = p.exp] { return exp->cancel.load() || stopping_flag(); };
    const StageOutput out = p.exp->launcher ? launch(p, ctx) : run_here(ctx);
    if (fs::exists(final_dir)) fs::remove_all(final_dir);
    fs::rename(partial, final_dir);
    c.status = "done";
    c.dir = rel;
    c.artifacts = artifacts_from_manifest(out.manifest, rel);
    c.results = out.results;
    c.cache_entry = store::CacheEntry{s.hash, s.kind, rel, 0};
  } catch (const StageCancelled&) {
    c.status = p.exp->cancel ? "cancelled" : "pending";
  } catch (const std::exception& e) {
    c.status = stopping_flag() ? "pending" : "failed";
    c.error = e.what();
  }
  try {
    store_.finish_stage(s.id, run_id, c);
  } catch (const std::exception& e) {
    c.status = "failed";
    c.error = std::string("recording the stage failed: ") + e.what();
    std::fprintf(stderr, "gwrl: stage %s: %s\n", s.key.c_str(), c.error.c_str());
  }
  set_status(c);
}

}  // namespace gwrl::experiment
