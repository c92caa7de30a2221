// Command-line flags for the gwrl subcommands: declared with a default and a help line,
// parsed from `--name value`, `--name=value` or a bare `--switch`. Anything undeclared is
// a UsageError, which the CLI turns into a one-line message and exit code 2.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace gwrl {

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class ArgParser {
 public:
  ArgParser(std::string program, std::string summary);

  // A flag that takes a value; `default_value` empty and `required` false means optional.
  ArgParser& option(const std::string& name, const std::string& default_value,
                    const std::string& help, bool required = false);
  // A boolean switch, false unless given.
  ArgParser& flag(const std::string& name, const std::string& help);

  // Parses args (without the program and command words). Returns false if --help was
  // given (help() has been printed to stdout); throws UsageError on bad input.
  bool parse(const std::vector<std::string>& args);

  bool given(const std::string& name) const;  // given on the command line
  std::string get(const std::string& name) const;
  int64_t get_int(const std::string& name) const;
  double get_double(const std::string& name) const;
  bool get_flag(const std::string& name) const;

  std::string help() const;

 private:
  struct Spec {
    std::string default_value, help;
    bool is_flag = false, required = false;
  };
  const Spec& spec(const std::string& name) const;

  std::string program_, summary_;
  std::vector<std::string> order_;
  std::map<std::string, Spec> specs_;
  std::map<std::string, std::string> values_;
};

// The pieces of a list given as text ("a,b,,c" -> a, b, c): split at `sep`, empty pieces
// dropped.
std::vector<std::string> split_list(const std::string& text, char sep = ',');

}  // namespace gwrl
