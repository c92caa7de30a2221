// make_env / env_names: the constructor of every environment in env_specs(); and the Env
// defaults that need code.
#include <stdexcept>

#include "envs/env.h"
#include "envs/factory_env.h"
#include "envs/simple_shapes.h"

namespace gwrl::envs {
namespace {

std::unique_ptr<Env> construct(EnvId id) {
  switch (id) {
    case EnvId::kSimpleShapes:
      return std::make_unique<SimpleShapesEnv>();
    case EnvId::kFactory:
      return std::make_unique<FactoryEnv>();
  }
  throw std::logic_error("make_env: an EnvId without a constructor");
}

}  // namespace

void Env::sample_hidden_object_item(Rng&, float*, uint8_t*, std::vector<float>*) const {
  throw std::logic_error(name() + ": its object never leaves the view");
}

std::unique_ptr<Env> make_env(const std::string& name) { return construct(env_spec(name).id); }

std::vector<std::string> env_names() {
  std::vector<std::string> names;
  for (const auto& s : env_specs()) names.push_back(s.name);
  return names;
}

}  // namespace gwrl::envs
