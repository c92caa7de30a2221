// squeue, parsed (see slurm_queue.h).
#include "experiment/slurm_queue.h"

#include <cstdio>
#include <ctime>
#include <set>
#include <sstream>
#include <vector>

#include "util/subprocess.h"

namespace gwrl::experiment {

bool terminal_state(const std::string& s) {
  static const std::set<std::string> t = {"COMPLETED", "CANCELLED",     "FAILED",    "TIMEOUT",
                                          "NODE_FAIL", "OUT_OF_MEMORY", "BOOT_FAIL", "DEADLINE",
                                          "REVOKED",   "SPECIAL_EXIT"};
  return t.count(s) > 0;
}

double end_epoch(const std::string& s) {
  std::tm tm{};
  if (std::sscanf(s.c_str(), "%d-%d-%dT%d:%d:%d", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour,
                  &tm.tm_min, &tm.tm_sec) != 6)
    return -1;
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  tm.tm_isdst = -1;
  const std::time_t t = std::mktime(&tm);
  return t == std::time_t(-1) ? -1 : double(t);
}

SlurmQueue::SlurmQueue(std::string comment, double interval)
    : comment_(std::move(comment)), interval_(interval) {}

std::map<std::string, SlurmJob> SlurmQueue::snapshot(bool fresh) {
  std::lock_guard lk(mu_);
  const auto now = std::chrono::steady_clock::now();
  if (fresh || !valid_ || now - taken_ > std::chrono::duration<double>(interval_)) refresh(now);
  return jobs_;
}

void SlurmQueue::refresh(std::chrono::steady_clock::time_point now) {
  // %i id, %j name, %T state, %r reason, %e end time, %k comment (last: it may hold '|');
  // --array: one line per array task, pending ones too.
  const auto r = run_command(
      {"squeue", "--me", "--states=all", "--array", "--noheader", "--format=%i|%j|%T|%r|%e|%k"});
  if (!r.ok()) {
    const std::string err = r.err.substr(0, r.err.find('\n'));
    std::fprintf(stderr, "gwrl: squeue failed (%d): %s\n", r.exit_code, err.c_str());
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

}  // namespace gwrl::experiment
