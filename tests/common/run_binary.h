// Runs the built gwrl binary (GWRL_BINARY) as a user would, capturing stdout+stderr.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace gwrl::test {

struct RunResult {
  int code;  // exit status, -1 if killed by a signal
  std::string out;
};

// with_stderr = false keeps stderr out of `out` (e.g. to parse JSON on stdout).
inline RunResult run_gwrl(const std::string& args, bool with_stderr = true) {
  const std::string cmd = std::string(GWRL_BINARY) + " " + args + (with_stderr ? " 2>&1" : "");
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return {-1, "popen failed"};
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace gwrl::test
