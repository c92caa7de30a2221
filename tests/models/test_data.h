// Small Simple Shapes datasets for the model tests, generated once per test process in a
// temporary directory (removed at exit).
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "common/temp_dir.h"
#include "envs/dataset.h"
#include "envs/env.h"

namespace gwrl::models::testing {

// A dataset of `env` (every item paired) generated into `dir`.
inline std::unique_ptr<envs::Dataset> make_test_dataset(const std::string& env, int64_t size,
                                                        int64_t held_out, uint64_t seed,
                                                        const std::string& dir) {
  envs::DatasetSpec spec;
  spec.size = size;
  spec.held_out_size = held_out;
  spec.paired_fraction = 1.0;
  spec.seed = seed;
  envs::generate_dataset(*envs::make_env(env), spec, dir, false);
  return std::make_unique<envs::Dataset>(dir);
}

// 256 training items (1% paired would be 3 of them: the low regime uses its own M),
// 64 held out.
inline const envs::Dataset& tiny_shapes_dataset() {
  static gwrl::test::TempDir dir("models_data");
  static std::unique_ptr<envs::Dataset> data =
      make_test_dataset("simple-shapes", 256, 64, 7, dir.str());
  return *data;
}

}  // namespace gwrl::models::testing
