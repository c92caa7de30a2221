// The dataset stage's settings table (see dataset_settings.h).
#include "envs/dataset_settings.h"

namespace gwrl::envs {

const SettingTable& dataset_settings() {
  using T = Setting::Type;
  static const SettingTable t(
      "dataset",
      {{"size",
        T::kInt,
        16,
        1e7,
        20000,
        {},
        "items rendered per environment, held-out ones included"},
       {"held_out", T::kInt, 0, 1e6, 1000, {}, "items kept out of training, for the evaluations"}});
  return t;
}

}  // namespace gwrl::envs
