// make_env / env_names: the table of every environment gwrl knows, by CLI name.
#include <functional>
#include <stdexcept>

#include "envs/env.h"
#include "envs/factory_env.h"
#include "envs/simple_shapes.h"

namespace gwrl::envs {
namespace {

struct EnvEntry {
  const char* name;
  std::function<std::unique_ptr<Env>()> make;
};

// One line per environment.
const std::vector<EnvEntry>& env_table() {
  static const std::vector<EnvEntry> table = {
      {"simple-shapes", [] { return std::make_unique<SimpleShapesEnv>(); }},
      {"factory", [] { return std::make_unique<FactoryEnv>(); }},
  };
  return table;
}

}  // namespace

std::unique_ptr<Env> make_env(const std::string& name) {
  for (const auto& e : env_table())
    if (name == e.name) return e.make();
  std::string known;
  for (const auto& e : env_table()) known += (known.empty() ? "" : ", ") + std::string(e.name);
  throw std::invalid_argument("unknown environment '" + name + "' (known: " + known + ")");
}

std::vector<std::string> env_names() {
  std::vector<std::string> names;
  for (const auto& e : env_table()) names.emplace_back(e.name);
  return names;
}

}  // namespace gwrl::envs
