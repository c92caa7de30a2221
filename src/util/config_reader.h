// A trainer's config struct read and written through its settings table (settings.h), written
// once for every such struct (the models' VaeConfig, GwConfig, AvaeConfig, rl's AlgoConfig):
// the visitors that bind each field to its setting's name, the former names renamed, the
// validation (the table's check of the struct's JSON, then the rules that join fields) and
// the reading of a JSON object over a base config.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>

#include "util/settings.h"

namespace gwrl {

// Visitors for a config's `fields(config, visit)` function, which calls visit(name, field)
// for each field bound to a setting: writing the fields into `j`...
inline auto json_writer(nlohmann::json& j) {
  return [&j](const char* name, const auto& value) { j[name] = value; };
}
// ...and reading them from `j`, values the table has checked.
inline auto json_reader(const nlohmann::json& j) {
  return [&j](const char* name, auto& value) {
    value = j.at(name).get<std::remove_reference_t<decltype(value)>>();
  };
}

// Old name -> current name of a config's fields that were renamed, so that files written
// before the rename still load.
using FormerNames = std::map<std::string, std::string>;
// The current name of `name`.
std::string current_name(const std::string& name, const FormerNames& former);
// `j` (if an object) with each field under its current name; other values as they are.
nlohmann::json with_current_names(const nlohmann::json& j, const FormerNames& former);

// How a config struct `Config` maps onto its table. Functions, not captures, so that a
// reader is a constant: `table` (every field's setting), `to_json` (every field, by its
// setting's name), `assign` (the fields from the object the table read), `rules` (what one
// setting's range cannot say; may be null), `current_names` (the JSON with former names
// replaced; may be null).
template <class Config>
struct ConfigReader {
  const SettingTable& (*table)();
  nlohmann::json (*to_json)(const Config&);
  void (*assign)(const nlohmann::json& checked, Config& c);
  void (*rules)(const Config& c, const std::string& path);
  nlohmann::json (*current_names)(const nlohmann::json& j);

  // Throws SettingError naming the first bad field under `path`.
  void validate(const Config& c, const std::string& path) const {
    table().read_json(to_json(c), path, nlohmann::json::object());
    if (rules) rules(c, path);
  }
  // The fields `j` has over `base`'s, checked by the table, then validated.
  Config from_json(const nlohmann::json& j, Config base, const std::string& path) const {
    const nlohmann::json v =
        table().read_json(current_names ? current_names(j) : j, path, to_json(base));
    assign(v, base);
    validate(base, path);
    return base;
  }
};

}  // namespace gwrl
