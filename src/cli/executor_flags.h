// The --executor and --slurm-* flags of `gwrl run` and `gwrl serve`: they build the
// executor block of experiment/executor_options.h (over a config's "executor" field),
// which one reader validates.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "experiment/executor_options.h"
#include "util/args.h"

namespace gwrl::cli {

void add_executor_flags(ArgParser& args);
// The executor block: `stored` (what a resumed experiment last ran with), the config's
// "executor" field over it, the flags over both; a layer that names another "kind" starts
// afresh. Not validated (read_executor does that).
nlohmann::json executor_block(const ArgParser& args, const nlohmann::json& config,
                              const nlohmann::json& stored);
bool executor_flags_given(const ArgParser& args);
// The config's "executor" block (if any) with the flags over it; throws SettingError.
experiment::ExecutorChoice executor_choice(const ArgParser& args, const nlohmann::json& config);

}  // namespace gwrl::cli
