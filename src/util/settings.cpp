// The settings tables' reader and validator (see settings.h).
#include "util/settings.h"

#include <algorithm>
#include <cmath>
#include <regex>
#include <sstream>

#include "util/args.h"

namespace gwrl {

using nlohmann::json;

SettingError::SettingError(std::string f, std::string m)
    : std::invalid_argument(f + ": " + m), field(std::move(f)), message(std::move(m)) {}

std::string field_path(const std::string& path, const std::string& name) {
  return path.empty() ? name : path + "." + name;
}

namespace {

// Integral values as integers (so 64 is written 64, not 64.0).
json number_json(double v) {
  if (v == std::floor(v) && std::fabs(v) < 9e15) return int64_t(v);
  return v;
}

}  // namespace

namespace {

// A setting of a non-numeric type (or a bool) with its default `value`.
Setting make(std::string name, Setting::Type type, nlohmann::json value, std::string help) {
  Setting s;
  s.name = std::move(name);
  s.type = type;
  s.value = std::move(value);
  s.help = std::move(help);
  return s;
}

}  // namespace

Setting Setting::boolean(std::string name, bool default_value, std::string help) {
  Setting s = make(std::move(name), Type::kBool, nullptr, std::move(help));
  s.max = 1;
  s.default_value = default_value ? 1 : 0;
  return s;
}

Setting Setting::choice(std::string name, std::vector<std::string> choices,
                        std::string default_value, std::string help) {
  Setting s = make(std::move(name), Type::kChoice, std::move(default_value), std::move(help));
  s.choices = std::move(choices);
  return s;
}

Setting Setting::int_list(std::string name, double min, double max, std::vector<int> default_value,
                          std::string help) {
  Setting s = make(std::move(name), Type::kIntList, default_value, std::move(help));
  s.min = min;
  s.max = max;
  return s;
}

Setting Setting::nested(std::string name, const SettingTable& table, std::string help) {
  Setting s = make(std::move(name), Type::kTable, nullptr, std::move(help));
  s.table = &table;
  return s;
}

Setting Setting::string(std::string name, std::string default_value, std::string pattern,
                        std::string pattern_help, std::string help) {
  Setting s = make(std::move(name), Type::kString, std::move(default_value), std::move(help));
  s.pattern = std::move(pattern);
  s.pattern_help = std::move(pattern_help);
  return s;
}

Setting Setting::string_list(std::string name, std::vector<std::string> default_value,
                             std::string pattern, std::string pattern_help, std::string help) {
  Setting s =
      string(std::move(name), "", std::move(pattern), std::move(pattern_help), std::move(help));
  s.type = Type::kStringList;
  s.value = std::move(default_value);
  return s;
}

Setting Setting::choice_list(std::string name, std::vector<std::string> choices,
                             std::vector<std::string> default_value, std::string help) {
  Setting s = choice(std::move(name), std::move(choices), "", std::move(help));
  s.type = Type::kChoiceList;
  s.value = std::move(default_value);
  return s;
}

Setting Setting::number_list(std::string name, double min, double max,
                             std::vector<double> default_value, std::string help) {
  Setting s = make(std::move(name), Type::kNumberList, nullptr, std::move(help));
  for (double v : default_value) s.value.push_back(number_json(v));
  s.min = min;
  s.max = max;
  return s;
}

Setting Setting::distinct_values() const {
  if (type != Type::kIntList && type != Type::kNumberList)
    throw std::logic_error(name + ": only an int or number list has distinct values");
  Setting s = *this;
  s.distinct = true;
  return s;
}

Setting Setting::added_later() const {
  Setting s = *this;
  s.hashed_at_default = false;
  return s;
}

Setting Setting::or_else(Setting other) const {
  Setting s = *this;
  s.alternative = std::make_shared<const Setting>(std::move(other));
  return s;
}

namespace {

// The JSON kind a setting's values have, for choosing between a setting and its
// alternative, and for the error when a value has neither's.
enum class Kind { kNumber, kBool, kString, kList, kObject, kOther };

Kind setting_kind(Setting::Type t) {
  switch (t) {
    case Setting::Type::kInt:
    case Setting::Type::kNumber:
      return Kind::kNumber;
    case Setting::Type::kBool:
      return Kind::kBool;
    case Setting::Type::kChoice:
    case Setting::Type::kString:
      return Kind::kString;
    case Setting::Type::kIntList:
    case Setting::Type::kStringList:
    case Setting::Type::kChoiceList:
    case Setting::Type::kNumberList:
      return Kind::kList;
    case Setting::Type::kTable:
      return Kind::kObject;
  }
  return Kind::kOther;
}

Kind json_kind(const json& j) {
  if (j.is_number()) return Kind::kNumber;
  if (j.is_boolean()) return Kind::kBool;
  if (j.is_string()) return Kind::kString;
  if (j.is_array()) return Kind::kList;
  if (j.is_object()) return Kind::kObject;
  return Kind::kOther;
}

std::string kind_text(Kind k) {
  switch (k) {
    case Kind::kNumber:
      return "a number";
    case Kind::kBool:
      return "true or false";
    case Kind::kString:
      return "a string";
    case Kind::kList:
      return "a list";
    case Kind::kObject:
      return "an object";
    case Kind::kOther:
      break;
  }
  return "?";
}

// A string value of a kString or kStringList setting, checked at `path`.
json check_string(const Setting& s, const json& j, const std::string& path, bool unset_ok) {
  if (!j.is_string()) throw SettingError(path, "must be a string (got " + show_json(j) + ")");
  const std::string v = j.get<std::string>();
  if (v.empty() && unset_ok) return j;
  if (!s.pattern.empty() && !std::regex_match(v, std::regex(s.pattern)))
    throw SettingError(path, "'" + v + "' is not " + s.pattern_help);
  return j;
}

std::string item_path(const std::string& path, size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

}  // namespace

double Setting::default_for(const std::string& env) const {
  if (!numeric()) throw std::logic_error(name + " is not a numeric setting");
  const auto it = env_defaults.find(env);
  return it == env_defaults.end() ? default_value : it->second;
}

json Setting::default_json(const std::string& env) const {
  switch (type) {
    case Type::kInt:
    case Type::kNumber:
      return number_json(default_for(env));
    case Type::kBool:
      return default_for(env) != 0;
    case Type::kChoice:
    case Type::kIntList:
    case Type::kString:
    case Type::kStringList:
    case Type::kChoiceList:
    case Type::kNumberList:
      return value;
    case Type::kTable:
      return table->defaults_json(env);
  }
  return nullptr;
}

json Setting::check(const json& j, const std::string& path) const {
  if (alternative) {
    const Kind own = setting_kind(type), other = setting_kind(alternative->type),
               given = json_kind(j);
    if (given == other && given != own) return alternative->check(j, path);
    if (given != own)
      throw SettingError(path, "must be " + kind_text(own) + " or " + kind_text(other) + " (got " +
                                   show_json(j) + ")");
  }
  switch (type) {
    case Type::kInt:
    case Type::kNumber:
      return number_json(read_number(j, path, min, max, type == Type::kInt));
    case Type::kBool:
      if (!j.is_boolean())
        throw SettingError(path, "must be true or false (got " + show_json(j) + ")");
      return j;
    case Type::kChoice:
      if (!j.is_string() ||
          std::find(choices.begin(), choices.end(), j.get<std::string>()) == choices.end())
        throw SettingError(path,
                           "must be one of " + join_names(choices) + " (got " + show_json(j) + ")");
      return j;
    case Type::kIntList:
    case Type::kNumberList: {
      const bool ints = type == Type::kIntList;
      if (!j.is_array() || j.empty())
        throw SettingError(path, std::string("must be a non-empty list of ") +
                                     (ints ? "integers" : "numbers") + " (got " + show_json(j) +
                                     ")");
      json out = json::array();
      for (size_t i = 0; i < j.size(); ++i) {
        out.push_back(number_json(read_number(j[i], item_path(path, i), min, max, ints)));
        if (distinct)
          for (size_t k = 0; k < i; ++k)
            if (out[k] == out[i])
              throw SettingError(item_path(path, i), show_json(j[i]) + " is listed twice");
      }
      return out;
    }
    case Type::kTable:
      return table->read_json(j, path, table->defaults_json(""));
    case Type::kString:
      return check_string(*this, j, path, value == "");
    case Type::kStringList: {
      if (!j.is_array())
        throw SettingError(path, "must be a list of strings (got " + show_json(j) + ")");
      for (size_t i = 0; i < j.size(); ++i) check_string(*this, j[i], item_path(path, i), false);
      return j;
    }
    case Type::kChoiceList: {
      if (!j.is_array() || j.empty())
        throw SettingError(path, "must be a non-empty list of " + join_names(choices) + " (got " +
                                     show_json(j) + ")");
      for (size_t i = 0; i < j.size(); ++i) {
        if (!j[i].is_string() ||
            std::find(choices.begin(), choices.end(), j[i].get<std::string>()) == choices.end())
          throw SettingError(item_path(path, i), "must be one of " + join_names(choices) +
                                                     " (got " + show_json(j[i]) + ")");
        for (size_t k = 0; k < i; ++k)
          if (j[k] == j[i])
            throw SettingError(item_path(path, i), show_json(j[i]) + " is listed twice");
      }
      return j;
    }
  }
  return j;
}

json Setting::parse_text(const std::string& text) const {
  if (type == Type::kChoice || type == Type::kString) return text;
  if ((type == Type::kStringList || type == Type::kChoiceList) && text.rfind('[', 0) != 0) {
    return split_list(text, type == Type::kStringList ? ' ' : ',');
  }
  if ((type == Type::kIntList || type == Type::kNumberList) && !text.empty() &&
      text.front() != '[') {
    json list = json::array();
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
      const json v = json::parse(item, nullptr, /*allow_exceptions=*/false);
      list.push_back(v.is_discarded() ? json(item) : v);
    }
    return list;
  }
  json v = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (v.is_discarded()) return text;
  if (type == Type::kBool && v.is_number() && (v == 0 || v == 1)) return v == 1;
  return v;
}

std::string Setting::type_name() const {
  switch (type) {
    case Type::kInt:
      return "int";
    case Type::kNumber:
      return "number";
    case Type::kBool:
      return "bool";
    case Type::kChoice:
      return "choice";
    case Type::kIntList:
      return "int_list";
    case Type::kTable:
      return "table";
    case Type::kString:
      return "string";
    case Type::kStringList:
      return "string_list";
    case Type::kChoiceList:
      return "choice_list";
    case Type::kNumberList:
      return "number_list";
  }
  return "?";
}

SettingTable::SettingTable(std::string family, std::vector<Setting> settings)
    : family_(std::move(family)), settings_(std::move(settings)) {
  for (const auto& s : settings_) {
    if (s.type == Setting::Type::kTable) {
      if (!s.table)
        throw std::logic_error(family_ + "." + s.name + ": a table setting without a table");
      continue;
    }
    try {
      if (s.numeric()) {
        s.check(s.default_json(""), s.name);
        for (const auto& [env, v] : s.env_defaults) s.check(s.default_json(env), s.name);
      } else {
        s.check(s.value, s.name);
      }
    } catch (const SettingError&) {
      throw std::logic_error(family_ + "." + s.name + ": a default outside its own range");
    }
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

json SettingTable::defaults_json(const std::string& env) const {
  json out = json::object();
  for (const auto& s : settings_) out[s.name] = s.default_json(env);
  return out;
}

json SettingTable::read_json(const json& j, const std::string& path, json base) const {
  if (!j.is_object()) throw SettingError(path, "must be an object (got " + show_json(j) + ")");
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!find(it.key()))
      throw SettingError(field_path(path, it.key()),
                         "unknown field (expected one of " + join_names(names()) + ")");
  for (const auto& s : settings_) {
    if (!j.contains(s.name)) continue;
    const std::string p = field_path(path, s.name);
    if (s.type == Setting::Type::kTable)  // a partial table reads over the base's
      base[s.name] = s.table->read_json(
          j[s.name], p, base.contains(s.name) ? base[s.name] : s.table->defaults_json(""));
    else
      base[s.name] = s.check(j[s.name], p);
  }
  return base;
}

json SettingTable::read_override_json(const std::string& name_value, const std::string& path,
                                      json base) const {
  const auto eq = name_value.find('=');
  if (eq == std::string::npos || eq == 0)
    throw SettingError(path, "'" + name_value + "' is not name=value");
  const std::string name = name_value.substr(0, eq), text = name_value.substr(eq + 1);
  const Setting* s = find(name);
  const json value = s ? s->parse_text(text) : json(text);
  return read_json(json{{name, value}}, path, std::move(base));
}

std::map<std::string, double> SettingTable::defaults(const std::string& env) const {
  std::map<std::string, double> out;
  for (const auto& s : settings_) out[s.name] = s.default_for(env);
  return out;
}

std::map<std::string, double> SettingTable::read(const json& j, const std::string& path,
                                                 std::map<std::string, double> base) const {
  return settings_numbers(read_json(j, path, settings_json(base)));
}

std::map<std::string, double> SettingTable::read_override(
    const std::string& name_value, const std::string& path,
    std::map<std::string, double> base) const {
  return settings_numbers(read_override_json(name_value, path, settings_json(base)));
}

namespace {

json describe_setting(const Setting& s, const std::vector<std::string>& envs) {
  json d = {{"name", s.name}, {"type", s.type_name()}, {"help", s.help}};
  if (s.type == Setting::Type::kTable) {
    d["settings"] = s.table->describe(envs);
    return d;
  }
  if (s.type == Setting::Type::kChoice || s.type == Setting::Type::kChoiceList) {
    d["choices"] = s.choices;
  } else if (s.type == Setting::Type::kString || s.type == Setting::Type::kStringList) {
    d["pattern"] = s.pattern;
    d["pattern_help"] = s.pattern_help;
  } else {
    d["min"] = s.min;
    d["max"] = s.max;
  }
  if (s.distinct) d["distinct"] = true;
  if (s.alternative) {  // its kind and range; the default is the setting's own
    d["or"] = describe_setting(*s.alternative, {});
    d["or"].erase("default");
    d["or"].erase("defaults");
  }
  d["default"] = s.default_json("");
  json defaults = json::object();
  for (const auto& env : envs) defaults[env] = s.default_json(env);
  d["defaults"] = defaults;
  return d;
}

}  // namespace

json SettingTable::describe(const std::vector<std::string>& envs) const {
  json out = json::array();
  for (const auto& s : settings_) out.push_back(describe_setting(s, envs));
  return out;
}

nlohmann::json SettingTable::hashed_json(nlohmann::json values, const std::string& env) const {
  for (const Setting& s : settings_)
    if (!s.hashed_at_default && values.contains(s.name) && values[s.name] == s.default_json(env))
      values.erase(s.name);
  return values;
}

SettingTable SettingTable::select(std::string family, const std::vector<std::string>& names,
                                  const json& defaults) const {
  std::vector<Setting> out;
  for (const auto& n : names) {
    const Setting* s = find(n);
    if (!s) throw std::logic_error(family_ + " has no setting " + n);
    out.push_back(defaults.contains(n) ? with_default(*s, defaults[n]) : *s);
  }
  return SettingTable(std::move(family), std::move(out));
}

Setting with_default(Setting s, const json& value) {
  if (s.numeric()) {
    s.default_value = value.is_boolean() ? double(value.get<bool>()) : value.get<double>();
    s.env_defaults.clear();
  } else {
    s.value = value;
  }
  return s;
}

double read_number(const json& j, const std::string& path, double min, double max, bool integer) {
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

std::string show_json(const json& j) {
  std::string s = j.dump();
  return s.size() > 40 ? s.substr(0, 37) + "..." : s;
}

std::string join_names(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s;
}

json settings_json(const std::map<std::string, double>& values) {
  json j = json::object();
  for (const auto& [k, v] : values) j[k] = number_json(v);
  return j;
}

std::map<std::string, double> settings_numbers(const json& values) {
  std::map<std::string, double> out;
  for (auto it = values.begin(); it != values.end(); ++it) {
    if (it->is_boolean())
      out[it.key()] = it->get<bool>() ? 1 : 0;
    else if (it->is_number())
      out[it.key()] = it->get<double>();
    else
      throw std::logic_error("setting " + it.key() + " is not numeric");
  }
  return out;
}

}  // namespace gwrl
