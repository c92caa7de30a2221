// Running another program and collecting its output, without a shell (no quoting to get
// wrong): posix_spawnp, which is safe in a multi-threaded process, unlike fork + exec.
#pragma once

#include <string>
#include <vector>

namespace gwrl {

struct CommandResult {
  int exit_code = -1;  // the program's exit status; 128 + N if killed by signal N; 127 if not found
  std::string out, err;
  bool ok() const { return exit_code == 0; }
};

// Runs argv[0] (looked up in PATH) with the rest as its arguments; stdin is /dev/null.
CommandResult run_command(const std::vector<std::string>& argv);

// Whether `name` is an executable file in one of PATH's directories.
bool in_path(const std::string& name);

}  // namespace gwrl
