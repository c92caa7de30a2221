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

// 256 training items (1% paired would be 3 of them: the low regime uses its own M),
// 64 held out.
inline const envs::Dataset& tiny_shapes_dataset() {
  static gwrl::test::TempDir dir("models_data");
  static std::unique_ptr<envs::Dataset> data = [] {
    const auto env = envs::make_env("simple-shapes");
    envs::DatasetSpec spec;
    spec.size = 256;
    spec.held_out_size = 64;
    spec.paired_fraction = 1.0;
    spec.seed = 7;
    envs::generate_dataset(*env, spec, dir.str(), false);
    return std::make_unique<envs::Dataset>(dir.str());
  }();
  return *data;
}

}  // namespace gwrl::models::testing
