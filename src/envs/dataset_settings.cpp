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
        "training items (U_v = U_attr = all of them); the held-out ones come on top"},
       {"held_out", T::kInt, 0, 1e6, 1000, {}, "items kept out of training, for the evaluations"},
       // Beyond the paper, which keeps the Factory table in view in every item
       // (docs/datasets.md, "Objects out of view").
       Setting{"out_of_view",
               T::kNumber,
               0,
               1,
               0,
               {},
               "share of items drawn with the object out of view (environments whose object "
               "can leave the view: Factory); 0 = always in view, as the paper"}
           .added_later()});
  return t;
}

}  // namespace gwrl::envs
