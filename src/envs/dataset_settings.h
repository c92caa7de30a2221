// The settings of a dataset stage as the experiment config names them (util/settings.h).
#pragma once

#include "util/settings.h"

namespace gwrl::envs {

const SettingTable& dataset_settings();  // size, held_out

}  // namespace gwrl::envs
