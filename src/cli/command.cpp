#include "cli/command.h"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <stdexcept>

#include "envs/env.h"
#include "util/args.h"

#ifndef GWRL_VERSION
#define GWRL_VERSION "0.0.0"
#endif

namespace gwrl::cli {
namespace {

std::vector<Command>& registry() {
  static std::vector<Command> r;
  return r;
}

void print_help() {
  std::printf(
      "gwrl %s: zero-shot cross-modal transfer of RL policies through a Global Workspace\n\n"
      "usage: gwrl <command> [flags]   (gwrl <command> --help for its flags)\n\ncommands:\n",
      GWRL_VERSION);
  auto sorted = registry();
  std::sort(sorted.begin(), sorted.end(), [](auto& a, auto& b) { return a.name < b.name; });
  for (const auto& c : sorted) std::printf("  %-18s %s\n", c.name.c_str(), c.summary.c_str());
  std::printf("\n  --help             this help\n  --version          print the version\n");
}

const Command* find(const std::vector<std::string>& words, size_t& used) {
  // Two-word names ("train vae") take precedence over one-word ones.
  for (size_t n : {size_t(2), size_t(1)}) {
    if (words.size() < n) continue;
    std::string name = words[0];
    for (size_t i = 1; i < n; ++i) name += " " + words[i];
    for (const auto& c : registry())
      if (c.name == name) {
        used = n;
        return &c;
      }
  }
  return nullptr;
}

// The subcommands of a group, when only the group word was given ("gwrl train").
bool print_group(const std::string& group) {
  bool any = false;
  for (const auto& c : registry())
    if (c.name.rfind(group + " ", 0) == 0) {
      if (!any) std::printf("usage: gwrl %s <what> [flags]\n\n", group.c_str());
      std::printf("  %-18s %s\n", c.name.c_str(), c.summary.c_str());
      any = true;
    }
  return any;
}

}  // namespace

void register_command(Command command) { registry().push_back(std::move(command)); }

int run_cli(int argc, char** argv) {
  std::vector<std::string> words(argv + 1, argv + argc);
  if (words.empty() || words[0] == "--help" || words[0] == "-h" || words[0] == "help") {
    print_help();
    return words.empty() ? 2 : 0;
  }
  if (words[0] == "--version") {
    std::printf("gwrl %s\n", GWRL_VERSION);
    return 0;
  }
  size_t used = 0;
  const Command* command = find(words, used);
  if (!command) {
    const bool group_only = words.size() == 1 || words[1].rfind("--", 0) == 0;
    if (group_only && print_group(words[0])) {
      const bool asked = words.size() > 1 && (words[1] == "--help" || words[1] == "-h");
      return asked ? 0 : 2;
    }
    std::fprintf(stderr, "gwrl: unknown command '%s' (see gwrl --help)\n", words[0].c_str());
    return 2;
  }
  try {
    return command->run(std::vector<std::string>(words.begin() + long(used), words.end()));
  } catch (const UsageError& e) {
    std::fprintf(stderr, "%s\n", e.what());  // already names the command
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gwrl %s: error: %s\n", command->name.c_str(), e.what());
    return 1;
  }
}

std::string existing_run_store(const std::string& data_dir) {
  const auto db = std::filesystem::path(data_dir) / "gwrl.db";
  if (!std::filesystem::exists(db)) throw std::runtime_error("no run store at " + db.string());
  return db.string();
}

std::string environment_help() {
  std::string help = "environment:";
  const std::vector<std::string> names = envs::env_names();
  for (size_t i = 0; i < names.size(); ++i) help += (i ? " | " : " ") + names[i];
  return help;
}

}  // namespace gwrl::cli
