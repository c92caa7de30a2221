// Small Simple Shapes datasets for the model tests, generated once per test process in a
// temporary directory (removed at exit).
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include "envs/dataset.h"
#include "envs/env.h"

namespace gwrl::models::testing {

class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    path_ = (std::filesystem::temp_directory_path() /
             ("gwrl_models_" + tag + "_" + std::to_string(getpid())))
                .string();
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// 256 training items (1% paired would be 3 of them: the low regime uses its own M),
// 64 held out.
inline const envs::Dataset& tiny_shapes_dataset() {
  static TempDir dir("data");
  static std::unique_ptr<envs::Dataset> data = [] {
    const auto env = envs::make_env("simple-shapes");
    envs::DatasetSpec spec;
    spec.size = 256;
    spec.held_out_size = 64;
    spec.paired_fraction = 1.0;
    spec.seed = 7;
    envs::generate_dataset(*env, spec, dir.path(), false);
    return std::make_unique<envs::Dataset>(dir.path());
  }();
  return *data;
}

}  // namespace gwrl::models::testing
