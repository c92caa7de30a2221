// Flags for the settings of a table (see setting_flags.h).
#include "cli/setting_flags.h"

#include <algorithm>
#include <sstream>

namespace gwrl::cli {
namespace {

std::string range_text(const Setting& s) {
  switch (s.type) {
    case Setting::Type::kChoice:
      return join_names(s.choices);
    case Setting::Type::kChoiceList:
      return "some of " + join_names(s.choices) + ", comma-separated";
    case Setting::Type::kBool:
      return "true or false";
    case Setting::Type::kIntList:
      return "sizes, e.g. 64,64";
    case Setting::Type::kNumberList: {
      std::ostringstream os;
      os << "comma-separated, each in [" << s.min << ", " << s.max << "]";
      return os.str();
    }
    case Setting::Type::kString:
      return s.pattern_help.empty() ? "a string" : s.pattern_help;
    case Setting::Type::kStringList:
      return "space-separated, each " + s.pattern_help;
    default:
      break;
  }
  std::ostringstream os;
  os << "[" << s.min << ", " << s.max << "]";
  return os.str();
}

}  // namespace

std::vector<SettingFlag> flags_named_as_settings(const SettingTable& table,
                                                 const std::vector<std::string>& except) {
  std::vector<SettingFlag> out;
  for (const auto& s : table.settings())
    if (s.type != Setting::Type::kTable &&
        std::find(except.begin(), except.end(), s.name) == except.end())
      out.push_back({s.name, s.name});
  return out;
}

void add_setting_flags(ArgParser& args, const SettingTable& table,
                       const std::vector<SettingFlag>& flags, const std::string& note) {
  for (const auto& f : flags) {
    const Setting* s = table.find(f.setting);
    if (!s) throw std::logic_error(table.family() + " has no setting " + f.setting);
    args.option(f.flag, "", s->help + "; " + range_text(*s) + " (" + note + ")");
  }
}

nlohmann::json read_setting_flags(const ArgParser& args, const SettingTable& table,
                                  const std::vector<SettingFlag>& flags, nlohmann::json block,
                                  const std::string& program, bool* given) {
  for (const auto& f : flags) {
    if (!args.given(f.flag)) continue;
    if (given) *given = true;
    try {
      block = table.read_override_json(f.setting + "=" + args.get(f.flag), "", std::move(block));
    } catch (const SettingError& e) {
      // "pi_hidden[1]" names the flag's "[1]".
      throw UsageError(program + ": --" + f.flag + e.field.substr(f.setting.size()) + ": " +
                       e.message);
    }
  }
  return block;
}

}  // namespace gwrl::cli
