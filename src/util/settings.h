// Typed settings, declared once: a table per family of settings (a stage's, a trainer's)
// gives each setting its name, type, range, default (per environment where they differ)
// and help text. The library that owns a family declares its table; the experiment JSON,
// the models' and rl's JSON, `--set`, /api/options and the launch form all read it, with
// one reader whose errors name the JSON path ("config.environments.factory.vae.width:
// must be in [4, 4096] (got 2)").
#pragma once

#include <map>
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

struct Setting {
  enum class Type { kInt, kNumber };
  std::string name;
  Type type = Type::kNumber;
  double min = 0, max = 0;                     // inclusive
  double default_value = 0;                    // for every environment...
  std::map<std::string, double> env_defaults;  // ...but these ("factory" -> 512)
  std::string help;

  double default_for(const std::string& env) const;
};

// The settings of one family, in declaration order.
class SettingTable {
 public:
  SettingTable(std::string family, std::vector<Setting> settings);

  const std::string& family() const { return family_; }
  const std::vector<Setting>& settings() const { return settings_; }
  const Setting* find(const std::string& name) const;  // nullptr if unknown
  std::vector<std::string> names() const;

  // Every setting at its default for `env`.
  std::map<std::string, double> defaults(const std::string& env) const;
  // `j` (an object at JSON path `path`) over `base`: unknown names, wrong types and values
  // out of range throw SettingError naming "path.name" (just "name" for an empty path).
  std::map<std::string, double> read(const nlohmann::json& j, const std::string& path,
                                     std::map<std::string, double> base) const;
  // One "name=value" override over `base` (`path` names where it came from in errors).
  std::map<std::string, double> read_override(const std::string& name_value,
                                              const std::string& path,
                                              std::map<std::string, double> base) const;
  // For /api/options: [{name, type, min, max, default, defaults: {env: value}, help}].
  nlohmann::json describe(const std::vector<std::string>& envs) const;

 private:
  std::string family_;
  std::vector<Setting> settings_;
};

// Shared by every reader of settings and of the experiment config, so their errors agree.
// A value checked as a number in [min, max] (an integer if `integer`).
double read_number(const nlohmann::json& j, const std::string& path, double min, double max,
                   bool integer);
// A JSON value shortened for an error message.
std::string show_json(const nlohmann::json& j);
std::string join_names(const std::vector<std::string>& names);
// Integral values as integers, the rest as numbers (canonical JSON of settings).
nlohmann::json settings_json(const std::map<std::string, double>& values);

}  // namespace gwrl
