// The subcommand registry of the gwrl executable. Each src/cli/<name>.cpp registers its
// commands with a static CommandRegistrar; names may have two words ("train vae").
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace gwrl::cli {

struct Command {
  std::string name;     // "serve", "train vae", "bench nn"
  std::string summary;  // one line for `gwrl --help`
  // Receives the arguments after the command words; returns the exit code. Throws
  // gwrl::UsageError for bad flags (exit 2) and std::exception for failures (exit 1).
  std::function<int(const std::vector<std::string>& args)> run;
};

void register_command(Command command);

struct CommandRegistrar {
  explicit CommandRegistrar(Command command) { register_command(std::move(command)); }
};

// Dispatches argv to a command; handles --help, --version and errors.
int run_cli(int argc, char** argv);

// <data_dir>/gwrl.db, for commands that read an existing data directory: throws
// std::runtime_error if there is no run store there (rather than creating an empty one).
std::string existing_run_store(const std::string& data_dir);

// The help text of an --env flag: the registered environments (envs::env_names), so a new
// environment shows up in every command's help without an edit here.
std::string environment_help();

}  // namespace gwrl::cli
