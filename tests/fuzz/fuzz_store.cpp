// libFuzzer target: opening a damaged run store (the SQLite file gwrl.db) and reading
// everything in it the way `gwrl serve` and `gwrl results` do. Seeds are real stores;
// a damaged one must give an exception, never a crash or a hang.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "store/run_store.h"

namespace fs = std::filesystem;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const fs::path dir = [] {
    auto p = fs::temp_directory_path() / ("gwrl_fuzz_store_" + std::to_string(::getpid()));
    fs::create_directories(p);
    return p;
  }();
  const fs::path db = dir / "gwrl.db";
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) fs::remove(db.string() + suffix);
  {
    std::ofstream out(db, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  }
  try {
    gwrl::store::RunStore store(db.string());
    for (const auto& e : store.experiments()) {
      for (const auto& s : store.stages(e.id)) {
        (void)store.stage_runs(s.id);
        for (const auto& name : store.metric_names(s.id)) (void)name.size();
        (void)store.metrics(s.id, 0, 1000);
        (void)store.artifacts(s.id);
      }
      (void)store.experiment_artifacts(e.id);
      (void)store.reset_unfinished_stages(e.id, true);  // what a resumed run does first
      (void)store.results(e.id);
    }
    (void)store.cache_entries();
  } catch (const std::exception&) {
  }
  return 0;
}
