// The job runner: executes the stages of experiments on a pool of worker threads, at
// most `concurrency` at a time, each as soon as its inputs are done; an experiment started
// with a launcher has its stages done elsewhere (Slurm jobs, at most `jobs_in_flight`),
// beside the others. A stage whose hash
// was already computed (by any experiment) reuses that output instead of running.
// Crash recovery: start() on an experiment left by a dead process puts its interrupted
// stages back to pending; they run again from their partial directory (checkpoints),
// finished ones are never redone. Stage outputs are written to "<dir>.partial" and renamed
// into place before the store records them as done.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "experiment/stage_context.h"
#include "experiment/stage_files.h"
#include "experiment/stage_launcher.h"
#include "store/run_store.h"

namespace gwrl::experiment {

struct RunnerOptions {
  std::string data_dir = "gwrl-data";
  int concurrency = 0;  // stages run here at once; 0 = the number of cores
  int cores = 0;        // threads shared by the running stages; 0 = the number of cores
  // Stages of experiments started with a launcher (Slurm jobs in flight) at once; their
  // watcher threads, which mostly sleep, start with the first such experiment.
  int jobs_in_flight = 256;
  ExecutorMap executors;
};

class Runner {
 public:
  Runner(store::RunStore& store, RunnerOptions options);
  ~Runner();  // shutdown()
  Runner(const Runner&) = delete;
  Runner& operator=(const Runner&) = delete;

  // Takes experiment `id` into this process and schedules its unfinished stages, done by
  // `launcher` (a Slurm one: slurm_launcher.h), or on this process's threads by
  // `executors` if null. Experiments with and without one run side by side.
  // Throws std::runtime_error if another live process is running it.
  void start(int64_t id, std::shared_ptr<StageLauncher> launcher = nullptr);
  // Stops an experiment: running stages are interrupted (status cancelled), nothing new
  // starts. start() again resumes it.
  void cancel(int64_t id);
  bool is_active(int64_t id);
  // Blocks until the experiment is no longer active (done, failed or cancelled).
  void wait(int64_t id);
  bool wait_for(int64_t id, int timeout_ms);
  // Interrupts everything (stages go back to pending, experiments to "interrupted") and
  // joins the workers. Called by the destructor.
  void shutdown();

  const std::string& data_dir() const { return options_.data_dir; }
  int concurrency() const { return options_.concurrency; }
  // How many stages really advance at once, for estimates of the time left: here, the
  // stages share `cores` threads, so at most min(concurrency, cores); with a launcher
  // (Slurm) the cluster's queue decides and this process cannot know it: 0.
  int parallel_stages(bool launched) const;

 private:
  struct Active {
    int64_t id = 0;
    std::vector<store::StageRecord> stages;
    std::map<std::string, size_t> index;    // key -> position in stages
    std::vector<std::vector<size_t>> deps;  // positions of each stage's inputs
    std::atomic<bool> cancel{false};
    int running = 0;
    std::shared_ptr<StageLauncher> launcher;  // null: its stages run here
  };
  struct Pick {
    std::shared_ptr<Active> exp;
    size_t stage = 0;
  };

  void worker_loop();
  void heartbeat_loop();
  bool pick(Pick& out);                                   // hold mu_
  bool update_blocked(Active& exp);                       // hold mu_; true if anything changed
  void maybe_finish(const std::shared_ptr<Active>& exp);  // hold mu_
  void execute(const Pick& p);
  bool try_reuse(const store::StageRecord& s, store::RunStore::Completion& c);
  bool inputs_intact(const Pick& p, const store::StageRecord& s);
  StageOutput run_here(StageContext& ctx);               // by options_.executors
  StageOutput launch(const Pick& p, StageContext& ctx);  // by options_.launcher
  void fill_inputs(const Active& exp, const store::StageRecord& s, StageContext& ctx);

  store::RunStore& store_;
  RunnerOptions options_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::map<int64_t, std::shared_ptr<Active>> active_;
  std::set<std::string> running_hashes_;
  OutputVerifier verifier_;
  std::map<std::string, int> readers_;  // stage hash -> running stages reading its output
  // Hashes whose output a reader found damaged: false until it has been computed again,
  // true after (found damaged then, it is failed instead of recomputed in a loop); erased
  // once a reader finds it intact, or a true one when its experiment is started again.
  std::map<std::string, bool> damaged_;
  int running_total_ = 0;
  int running_here_ = 0;       // of which on this process's threads (at most concurrency)
  bool job_watchers_ = false;  // the jobs_in_flight threads for launched stages started
  // The cores of each stage running on this process's threads, in start order; shared
  // out anew whenever one starts or ends (share_cores), never more threads than cores
  // while the stages are no more than the cores.
  std::vector<std::shared_ptr<std::atomic<int>>> stage_cores_;
  void share_cores();  // under mu_
  bool stopping_ = false;
  std::atomic<bool> stop_flag_{false};  // stopping_, readable without mu_
  bool stopping_flag() const { return stop_flag_.load(); }
  std::vector<std::thread> workers_;
  std::thread heartbeat_;
};

bool process_alive(int64_t pid);
// The experiment's owner is another process that is alive and whose heartbeat is fresh.
bool owned_by_another_live_process(const store::ExperimentRecord& e);

}  // namespace gwrl::experiment
