#include "util/args.h"

#include <cstdio>
#include <sstream>

namespace gwrl {

ArgParser::ArgParser(std::string program, std::string summary)
    : program_(std::move(program)), summary_(std::move(summary)) {}

ArgParser& ArgParser::option(const std::string& name, const std::string& default_value,
                             const std::string& help, bool required) {
  specs_[name] = Spec{default_value, help, false, required};
  order_.push_back(name);
  return *this;
}

ArgParser& ArgParser::flag(const std::string& name, const std::string& help) {
  specs_[name] = Spec{"", help, true, false};
  order_.push_back(name);
  return *this;
}

bool ArgParser::parse(const std::vector<std::string>& args) {
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::fputs(help().c_str(), stdout);
      return false;
    }
    if (a.rfind("--", 0) != 0)
      throw UsageError(program_ + ": unexpected argument '" + a + "' (see --help)");
    std::string name = a.substr(2), value;
    const auto eq = name.find('=');
    const bool inline_value = eq != std::string::npos;
    if (inline_value) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    const auto it = specs_.find(name);
    if (it == specs_.end())
      throw UsageError(program_ + ": unknown flag '--" + name + "' (see --help)");
    if (it->second.is_flag) {
      if (inline_value) throw UsageError(program_ + ": --" + name + " takes no value");
      value.assign(1, '1');  // not = "1": g++ 12 -O3 warns falsely (-Wrestrict, GCC PR105329)
    } else if (!inline_value) {
      if (i + 1 >= args.size()) throw UsageError(program_ + ": --" + name + " needs a value");
      value = args[++i];
    }
    values_[name] = value;
  }
  for (const auto& name : order_)
    if (specs_[name].required && !values_.count(name))
      throw UsageError(program_ + ": --" + name + " is required (see --help)");
  return true;
}

const ArgParser::Spec& ArgParser::spec(const std::string& name) const {
  const auto it = specs_.find(name);
  if (it == specs_.end())
    throw std::logic_error(program_ + ": flag --" + name + " was never declared");
  return it->second;
}

bool ArgParser::given(const std::string& name) const {
  spec(name);
  return values_.count(name) > 0;
}

std::string ArgParser::get(const std::string& name) const {
  const auto it = values_.find(name);
  return it != values_.end() ? it->second : spec(name).default_value;
}

int64_t ArgParser::get_int(const std::string& name) const {
  const std::string v = get(name);
  try {
    size_t used = 0;
    const long long r = std::stoll(v, &used);
    if (used == v.size()) return r;
  } catch (const std::exception&) {
  }
  throw UsageError(program_ + ": --" + name + " expects an integer, got '" + v + "'");
}

double ArgParser::get_double(const std::string& name) const {
  const std::string v = get(name);
  try {
    size_t used = 0;
    const double r = std::stod(v, &used);
    if (used == v.size()) return r;
  } catch (const std::exception&) {
  }
  throw UsageError(program_ + ": --" + name + " expects a number, got '" + v + "'");
}

bool ArgParser::get_flag(const std::string& name) const {
  return spec(name).is_flag && values_.count(name) > 0;
}

std::string ArgParser::help() const {
  std::ostringstream out;
  out << "usage: " << program_ << " [flags]";
  out << "\n\n" << summary_ << "\n\nflags:\n";
  for (const auto& name : order_) {
    const Spec& s = specs_.at(name);
    std::string left = "  --" + name + (s.is_flag ? "" : " VALUE");
    if (left.size() < 28) left.resize(28, ' ');
    out << left << " " << s.help;
    if (s.required)
      out << " (required)";
    else if (!s.is_flag && !s.default_value.empty())
      out << " [default: " << s.default_value << "]";
    out << "\n";
  }
  out << "  --help                     show this help\n";
  return out.str();
}

std::vector<std::string> split_list(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string piece; std::getline(ss, piece, sep);)
    if (!piece.empty()) out.push_back(piece);
  return out;
}

}  // namespace gwrl
