// The files of a stage directory that the runner, and a batch job running the stage on
// another node, agree on. A finished stage directory holds its kind's outputs plus
// results.json (result rows) and manifest.json (every other file with size and sha256).
// While a stage runs as a Slurm job, <stage>.partial/.job/ holds the exchange between the
// controller (the only process that writes the run store) and the job:
//   spec.json      controller: key, kind, hash, config, inputs (relative to the data
//                  directory), input_configs, threads
//   job.sh         controller: the batch script (exec gwrl stage exec ...)
//   job_id         controller: the Slurm job id, once sbatch returned it
//   submissions    controller: one line per sbatch (job id and time), never rewritten
//   status.json    job: {"status": running|done|failed|cancelled|requeued, "error", "job_id",
//                  "sealed_at" (done: epoch seconds)}
//   progress       job: the stage's last progress fraction
//   metrics.jsonl  job: one {"step", "name", "value"} per line, appended
//   imported       controller: how many bytes of metrics.jsonl are in the run store
//   slurm-<id>.out the job's output
// manifest.json leaves .job/ out: the outputs are the same whichever way the stage ran.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "store/records.h"

namespace gwrl::experiment {

inline constexpr char kJobDir[] = ".job";

nlohmann::json read_json_file(const std::filesystem::path& p);  // throws naming the file
// Written to a temporary name and renamed, so a reader never sees half a file.
void write_json_atomic(const std::filesystem::path& p, const nlohmann::json& j);
void write_text_atomic(const std::filesystem::path& p, const std::string& text);

// Every file of a stage directory except manifest.json and .job/, with size and sha256.
nlohmann::json scan_stage_files(const std::filesystem::path& dir);
// Whether every file the manifest lists is there with its size and sha256. A directory
// changed after its manifest was written (a truncated checkpoint, a file edited or lost)
// is recomputed, never used.
bool manifest_intact(const std::filesystem::path& dir, const nlohmann::json& manifest);

// Checks finished stage directories against their manifests before a dependent stage
// reads them. A file is hashed again only when its stat (size, inode, mtime, ctime)
// changed since it last matched, so verifying a dataset of gigabytes before each of the
// stages that read it costs one hash per change, not one per stage; any write, even one
// that restores the mtime, moves the ctime. Thread-safe.
class OutputVerifier {
 public:
  // "" when manifest.json is there and every file it lists matches; else what does not
  // ("<dir>/model.ckpt: 812 bytes, its manifest says 4096").
  std::string mismatch(const std::filesystem::path& dir);

 private:
  struct Stamp {
    int64_t size = 0, inode = 0, mtime_ns = 0, ctime_ns = 0;
    std::string sha256;
    bool operator==(const Stamp&) const = default;
  };
  std::mutex mutex_;
  std::map<std::string, Stamp> matched_;  // path -> stamp and hash when it last matched
};
// Writes results.json and then manifest.json (last: its presence means the outputs are
// complete); returns the manifest.
nlohmann::json seal_stage_dir(const std::filesystem::path& dir, const std::string& key,
                              const std::string& kind, const std::string& hash,
                              const std::vector<store::ResultRow>& results);

}  // namespace gwrl::experiment
