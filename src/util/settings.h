// Typed settings, declared once: a table per family of settings (a stage's, a trainer's)
// gives each setting its name, type (int, number, bool, string, one of named choices, a list
// of ints, strings or choices, nested table), range, default (per environment where they
// differ) and help text. The
// library that owns a family declares its table; the experiment JSON, the models' and rl's
// JSON, `--set`, the CLI flags, /api/options and the launch form all read it, with one reader
// whose errors name the JSON path ("config.environments.factory.vae.width: must be in
// [4, 4096] (got 2)"). docs/pipeline.md, "Settings", says where each table is declared.
#pragma once

#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace gwrl {

// A value that cannot be used. `field` is the JSON path ("config.regimes[1]"), `message`
// what is wrong with it; what() is "field: message".
struct SettingError : std::invalid_argument {
  SettingError(std::string field, std::string message);
  std::string field, message;
};

class SettingTable;

struct Setting {
  // kInt and kNumber lie in [min, max]; kBool is true or false (default_value 0 or 1);
  // kString matches `pattern` (whole, ECMAScript; none: any string; "" is always taken when
  // the default is "", meaning not set); kChoice is one of `choices`; kIntList a non-empty
  // list of ints in [min, max]; kStringList a list of strings that each match `pattern`;
  // kChoiceList a non-empty list of distinct `choices`; kNumberList a non-empty list of
  // numbers in [min, max]; kTable an object read by `table`. `distinct` int and number
  // lists refuse a value listed twice. The non-numeric types take their default from
  // `value`. A setting with an `alternative` also takes a value of that setting's JSON kind
  // (a count or a list of seeds), read by it.
  enum class Type {
    kInt,
    kNumber,
    kBool,
    kChoice,
    kIntList,
    kTable,
    kString,
    kStringList,
    kChoiceList,
    kNumberList
  };
  std::string name;
  Type type = Type::kNumber;
  double min = 0, max = 0;                     // inclusive
  double default_value = 0;                    // for every environment...
  std::map<std::string, double> env_defaults;  // ...but these ("factory" -> 512)
  std::string help;
  // (Initialised here, so that the numeric settings' {name, type, min, max, default,
  // env_defaults, help} leaves them out without a -Wmissing-field-initializers warning.)
  std::vector<std::string> choices = {};  // kChoice, kChoiceList
  nlohmann::json value = nullptr;         // default of the non-numeric types
  const SettingTable* table = nullptr;    // kTable
  std::string pattern = {};               // kString, kStringList
  std::string pattern_help = {};          // what matches, for errors: "a Slurm time (H:M:S)"
  bool distinct = false;                  // kIntList, kNumberList
  // False for a setting added after stages were stored: a stage's canonical config leaves
  // it out while it holds its default, so that those stages keep their hashes.
  bool hashed_at_default = true;
  std::shared_ptr<const Setting> alternative = nullptr;

  static Setting boolean(std::string name, bool default_value, std::string help);
  static Setting choice(std::string name, std::vector<std::string> choices,
                        std::string default_value, std::string help);
  static Setting int_list(std::string name, double min, double max, std::vector<int> default_value,
                          std::string help);
  static Setting nested(std::string name, const SettingTable& table, std::string help);
  static Setting string(std::string name, std::string default_value, std::string pattern,
                        std::string pattern_help, std::string help);
  static Setting string_list(std::string name, std::vector<std::string> default_value,
                             std::string pattern, std::string pattern_help, std::string help);
  static Setting choice_list(std::string name, std::vector<std::string> choices,
                             std::vector<std::string> default_value, std::string help);
  static Setting number_list(std::string name, double min, double max,
                             std::vector<double> default_value, std::string help);
  // This setting, refusing a value listed twice (an int or number list).
  Setting distinct_values() const;
  // This setting, left out of a stage's hash at its default (hashed_at_default).
  Setting added_later() const;
  // This setting, also taking a value of `other`'s JSON kind, read by `other`.
  Setting or_else(Setting other) const;

  bool numeric() const {
    return type == Type::kInt || type == Type::kNumber || type == Type::kBool;
  }
  double default_for(const std::string& env) const;  // numeric settings
  nlohmann::json default_json(const std::string& env) const;
  // `j` checked against this setting's type and range; errors name `path`.
  nlohmann::json check(const nlohmann::json& j, const std::string& path) const;
  // A command-line word ("3e-4", "true", "linear", "[64,64]" or "64,64"; a string list's
  // words apart by spaces: "--qos=x --exclusive") as this setting's JSON.
  nlohmann::json parse_text(const std::string& text) const;
  // int, number, bool, choice, int_list, table, string, string_list, choice_list,
  // number_list
  std::string type_name() const;
};

// The settings of one family, in declaration order.
class SettingTable {
 public:
  SettingTable(std::string family, std::vector<Setting> settings);

  const std::string& family() const { return family_; }
  const std::vector<Setting>& settings() const { return settings_; }
  const Setting* find(const std::string& name) const;  // nullptr if unknown
  std::vector<std::string> names() const;

  // Values as JSON objects (every type).
  // Every setting at its default for `env`.
  nlohmann::json defaults_json(const std::string& env) const;
  // `j` (an object at JSON path `path`) over `base`: unknown names, wrong types and values
  // out of range throw SettingError naming "path.name" (just "name" for an empty path).
  nlohmann::json read_json(const nlohmann::json& j, const std::string& path,
                           nlohmann::json base) const;
  // One "name=value" override over `base` (`path` names where it came from in errors);
  // the value is read as the setting's type would be written on a command line.
  nlohmann::json read_override_json(const std::string& name_value, const std::string& path,
                                    nlohmann::json base) const;

  // The same for tables of numeric settings (bools as 0 and 1), as name -> value.
  std::map<std::string, double> defaults(const std::string& env) const;
  std::map<std::string, double> read(const nlohmann::json& j, const std::string& path,
                                     std::map<std::string, double> base) const;
  std::map<std::string, double> read_override(const std::string& name_value,
                                              const std::string& path,
                                              std::map<std::string, double> base) const;

  // For /api/options: [{name, type, min, max, default, defaults: {env: value}, help}], with
  // `choices` for a choice or choice list, `pattern` and `pattern_help` for a string or
  // string list (instead of min and max), `settings` (the same, of the nested table) for a
  // table, `distinct` for a list that refuses repeats, and `or` (the alternative's
  // description) for a setting with an alternative.
  nlohmann::json describe(const std::vector<std::string>& envs) const;

  // `values` (this table's settings, by name) without the added_later() ones that hold
  // their default for `env`: what a stage hashes.
  nlohmann::json hashed_json(nlohmann::json values, const std::string& env) const;
  // A table of some of these settings (in `names`' order), with other defaults where
  // `defaults` gives them: a stage's view of a trainer's settings.
  SettingTable select(std::string family, const std::vector<std::string>& names,
                      const nlohmann::json& defaults = nlohmann::json::object()) const;

 private:
  std::string family_;
  std::vector<Setting> settings_;
};

// A setting's copy with another default (a JSON value of its type).
Setting with_default(Setting s, const nlohmann::json& value);

// "path.name", or "name" for an empty path: a field's JSON path in errors.
std::string field_path(const std::string& path, const std::string& name);

// Shared by every reader of settings and of the experiment config, so their errors agree.
// A value checked as a number in [min, max] (an integer if `integer`).
double read_number(const nlohmann::json& j, const std::string& path, double min, double max,
                   bool integer);
// A JSON value shortened for an error message.
std::string show_json(const nlohmann::json& j);
std::string join_names(const std::vector<std::string>& names);
// Integral values as integers, the rest as numbers (canonical JSON of settings).
nlohmann::json settings_json(const std::map<std::string, double>& values);
// A JSON object of numeric settings (bools as 0 and 1) as name -> value.
std::map<std::string, double> settings_numbers(const nlohmann::json& values);

}  // namespace gwrl
