// The settings tables' reader and validator (see settings.h).
#include "util/settings.h"

#include <cmath>
#include <sstream>

namespace gwrl {

SettingError::SettingError(std::string f, std::string m)
    : std::invalid_argument(f + ": " + m), field(std::move(f)), message(std::move(m)) {}

double Setting::default_for(const std::string& env) const {
  const auto it = env_defaults.find(env);
  return it == env_defaults.end() ? default_value : it->second;
}

SettingTable::SettingTable(std::string family, std::vector<Setting> settings)
    : family_(std::move(family)), settings_(std::move(settings)) {
  for (const auto& s : settings_) {
    auto check = [&](double v) {
      if (!(v >= s.min && v <= s.max) || (s.type == Setting::Type::kInt && v != std::floor(v)))
        throw std::logic_error(family_ + "." + s.name + ": a default outside its own range");
    };
    check(s.default_value);
    for (const auto& [env, v] : s.env_defaults) check(v);
  }
}

const Setting* SettingTable::find(const std::string& name) const {
  for (const auto& s : settings_)
    if (s.name == name) return &s;
  return nullptr;
}

std::vector<std::string> SettingTable::names() const {
  std::vector<std::string> out;
  for (const auto& s : settings_) out.push_back(s.name);
  return out;
}

std::map<std::string, double> SettingTable::defaults(const std::string& env) const {
  std::map<std::string, double> out;
  for (const auto& s : settings_) out[s.name] = s.default_for(env);
  return out;
}

std::map<std::string, double> SettingTable::read(const nlohmann::json& j, const std::string& path,
                                                 std::map<std::string, double> base) const {
  if (!j.is_object()) throw SettingError(path, "must be an object (got " + show_json(j) + ")");
  auto field = [&path](const std::string& name) { return path.empty() ? name : path + "." + name; };
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!find(it.key()))
      throw SettingError(field(it.key()),
                         "unknown field (expected one of " + join_names(names()) + ")");
  for (const auto& s : settings_)
    if (j.contains(s.name))
      base[s.name] =
          read_number(j[s.name], field(s.name), s.min, s.max, s.type == Setting::Type::kInt);
  return base;
}

std::map<std::string, double> SettingTable::read_override(
    const std::string& name_value, const std::string& path,
    std::map<std::string, double> base) const {
  const auto eq = name_value.find('=');
  if (eq == std::string::npos || eq == 0)
    throw SettingError(path, "'" + name_value + "' is not name=value");
  const std::string name = name_value.substr(0, eq), text = name_value.substr(eq + 1);
  nlohmann::json value = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (value.is_discarded()) value = text;
  return read(nlohmann::json{{name, value}}, path, std::move(base));
}

nlohmann::json SettingTable::describe(const std::vector<std::string>& envs) const {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& s : settings_) {
    nlohmann::json defaults = nlohmann::json::object();
    for (const auto& env : envs) defaults[env] = settings_json({{"v", s.default_for(env)}})["v"];
    out.push_back({{"name", s.name},
                   {"type", s.type == Setting::Type::kInt ? "int" : "number"},
                   {"min", s.min},
                   {"max", s.max},
                   {"default", settings_json({{"v", s.default_value}})["v"]},
                   {"defaults", defaults},
                   {"help", s.help}});
  }
  return out;
}

double read_number(const nlohmann::json& j, const std::string& path, double min, double max,
                   bool integer) {
  if (!j.is_number()) throw SettingError(path, "must be a number (got " + show_json(j) + ")");
  const double v = j.get<double>();
  if (integer && v != std::floor(v))
    throw SettingError(path, "must be an integer (got " + show_json(j) + ")");
  if (!(v >= min && v <= max)) {
    std::ostringstream os;
    os << "must be in [" << min << ", " << max << "] (got " << show_json(j) << ")";
    throw SettingError(path, os.str());
  }
  return v;
}

std::string show_json(const nlohmann::json& j) {
  std::string s = j.dump();
  return s.size() > 40 ? s.substr(0, 37) + "..." : s;
}

std::string join_names(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s;
}

nlohmann::json settings_json(const std::map<std::string, double>& values) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [k, v] : values) {
    if (v == std::floor(v) && std::fabs(v) < 9e15)
      j[k] = int64_t(v);
    else
      j[k] = v;
  }
  return j;
}

}  // namespace gwrl
