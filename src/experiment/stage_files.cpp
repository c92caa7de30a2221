// Stage directory files (see stage_files.h).
#include "experiment/stage_files.h"

#include <sys/stat.h>

#include <algorithm>
#include <fstream>

#include "experiment/results.h"
#include "store/sha256.h"

namespace gwrl::experiment {
namespace fs = std::filesystem;
using nlohmann::json;

json read_json_file(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw std::runtime_error(p.string() + ": " + e.what());
  }
}

void write_text_atomic(const fs::path& p, const std::string& text) {
  const fs::path tmp = p.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, p);
}

void write_json_atomic(const fs::path& p, const json& j) { write_text_atomic(p, j.dump(2) + "\n"); }

json scan_stage_files(const fs::path& dir) {
  json files = json::array();
  std::vector<fs::path> paths;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator();
       ++it) {
    if (it->is_directory() && it->path().filename() == kJobDir) {
      it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file() && it->path().filename() != "manifest.json")
      paths.push_back(it->path());
  }
  std::sort(paths.begin(), paths.end());
  for (const auto& p : paths)
    files.push_back({{"name", fs::relative(p, dir).string()},
                     {"size", int64_t(fs::file_size(p))},
                     {"sha256", store::sha256_file(p.string())}});
  return files;
}

bool manifest_intact(const fs::path& dir, const json& m) {
  for (const auto& f : m.at("files")) {
    const fs::path p = dir / f.at("name").get<std::string>();
    std::error_code ec;
    const auto size = fs::file_size(p, ec);
    if (ec || int64_t(size) != f.at("size").get<int64_t>()) return false;
    if (store::sha256_file(p.string()) != f.at("sha256").get<std::string>()) return false;
  }
  return true;
}

std::string OutputVerifier::mismatch(const fs::path& dir) {
  const fs::path manifest_file = dir / "manifest.json";
  if (!fs::exists(manifest_file)) return manifest_file.string() + " is missing";
  json m;
  try {
    m = read_json_file(manifest_file);
    for (const auto& f : m.at("files")) {
      const fs::path p = dir / f.at("name").get<std::string>();
      const int64_t size = f.at("size").get<int64_t>();
      const std::string sha = f.at("sha256").get<std::string>();
      struct stat st {};
      if (::stat(p.c_str(), &st) != 0) return p.string() + " is missing";
      if (int64_t(st.st_size) != size)
        return p.string() + ": " + std::to_string(st.st_size) + " bytes, its manifest says " +
               std::to_string(size);
      const Stamp now{int64_t(st.st_size), int64_t(st.st_ino),
                      int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec,
                      int64_t(st.st_ctim.tv_sec) * 1000000000 + st.st_ctim.tv_nsec, sha};
      {
        std::lock_guard lock(mutex_);
        const auto it = matched_.find(p.string());
        if (it != matched_.end() && it->second == now) continue;
      }
      if (store::sha256_file(p.string()) != sha)
        return p.string() +
               ": its sha256 differs from its manifest's (changed after it was written)";
      std::lock_guard lock(mutex_);
      matched_[p.string()] = now;
    }
  } catch (const std::exception& e) {  // an unreadable manifest, or one missing its fields
    return manifest_file.string() + ": " + e.what();
  }
  return "";
}

json seal_stage_dir(const fs::path& dir, const std::string& key, const std::string& kind,
                    const std::string& hash, const std::vector<store::ResultRow>& results) {
  write_json_atomic(dir / "results.json", result_rows_to_json(results));
  json manifest = {{"hash", hash}, {"kind", kind}, {"key", key}, {"files", scan_stage_files(dir)}};
  write_json_atomic(dir / "manifest.json", manifest);
  return manifest;
}

}  // namespace gwrl::experiment
