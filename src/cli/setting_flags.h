// Command-line flags for the settings of a table (util/settings.h): one flag each, its help
// and range from the table, read through the table's reader, so a flag is checked like the
// same field of a JSON config. `gwrl train policy` (rl's table), `gwrl train vae|gw|avae`
// (the model stages' tables) and the --executor/--slurm-* flags (the executor block's) use
// them.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "util/args.h"
#include "util/settings.h"

namespace gwrl::cli {

struct SettingFlag {
  std::string flag;     // without "--"
  std::string setting;  // its name in the table
};

// Every setting of `table` but `except`, each under its own name.
std::vector<SettingFlag> flags_named_as_settings(const SettingTable& table,
                                                 const std::vector<std::string>& except = {});

// Declares the flags, with the setting's help, its range and `note` ("default: the preset's").
void add_setting_flags(ArgParser& args, const SettingTable& table,
                       const std::vector<SettingFlag>& flags, const std::string& note);

// The flags given, each read as the setting's type is written on a command line, over
// `block` (a JSON object of the table's settings). Throws UsageError "PROGRAM: --flag:
// message". `given` (if not null) says whether any of them was.
nlohmann::json read_setting_flags(const ArgParser& args, const SettingTable& table,
                                  const std::vector<SettingFlag>& flags, nlohmann::json block,
                                  const std::string& program, bool* given = nullptr);

}  // namespace gwrl::cli
