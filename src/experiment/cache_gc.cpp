// Stage-cache garbage collection (see cache_gc.h).
#include "experiment/cache_gc.h"

#include <algorithm>
#include <filesystem>
#include <set>
#include <stdexcept>

#include "experiment/stages.h"

namespace gwrl::experiment {

namespace fs = std::filesystem;

namespace {

int64_t tree_bytes(const fs::path& dir) {
  int64_t total = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) total += int64_t(e.file_size());
  return total;
}

std::set<std::string> referenced_dirs(ExperimentService& service) {
  std::set<std::string> refs;
  for (const auto& e : service.list()) {
    if (service.is_running_anywhere(e))
      throw std::runtime_error("experiment " + std::to_string(e.id) +
                               " is running: collect garbage when no experiment runs");
    for (const auto& st : service.stages(e.id)) {
      const std::string dir = stage_dir(st.kind, st.hash);
      refs.insert(dir);
      refs.insert(dir + kPartialSuffix);
      if (!st.dir.empty()) refs.insert(st.dir);
    }
  }
  return refs;
}

}  // namespace

GcReport collect_garbage(ExperimentService& service, const std::string& data_dir, bool dry_run) {
  const std::set<std::string> refs = referenced_dirs(service);
  GcReport report;
  const fs::path cache = fs::path(data_dir) / "cache";
  if (fs::exists(cache))
    for (const auto& entry : fs::directory_iterator(cache)) {
      const std::string rel = "cache/" + entry.path().filename().string();
      if (refs.count(rel)) {
        report.kept += !rel.ends_with(kPartialSuffix);
        continue;
      }
      report.removed.push_back(rel);
      report.bytes += entry.is_directory() ? tree_bytes(entry.path()) : int64_t(entry.file_size());
    }
  std::sort(report.removed.begin(), report.removed.end());
  if (dry_run) return report;
  // Rows first: a cache row whose directory is gone would only be dropped at its next
  // lookup, but a directory without its row is harmless.
  for (const auto& c : service.store().cache_entries())
    if (!refs.count(c.dir)) service.store().cache_remove(c.hash);
  for (const auto& rel : report.removed) fs::remove_all(fs::path(data_dir) / rel);
  return report;
}

}  // namespace gwrl::experiment
