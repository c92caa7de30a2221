// The spec of every environment (see env_spec.h), beside the constants of the
// environments themselves, so the two cannot drift.
#include "envs/env_spec.h"

#include <cstdio>
#include <stdexcept>

#include "envs/factory_env.h"
#include "envs/simple_shapes.h"

namespace gwrl::envs {
namespace {

EnvSpec simple_shapes_spec() {
  return {
      EnvId::kSimpleShapes,
      "simple-shapes",
      "Simple Shapes",
      shapes::kImageSize,
      3,
      {"class 0 (diamond)", "class 1 (egg)", "class 2 (triangle)", "x", "y", "size", "cos \u03b8",
       "sin \u03b8", "r", "g", "b"},
      true,
      {"no-op", "x+1", "y+1", "x\u22121", "y\u22121", "\u03b8+\u03c0/32", "\u03b8\u2212\u03c0/32"},
      SimpleShapesEnv::kMaxSteps,
      0.01,
      {}};
}

EnvSpec factory_spec() {
  return {EnvId::kFactory,
          "factory",
          "Factory",
          factory::kImageSize,
          0,
          {"robot x", "robot y", "robot cos \u03b8", "robot sin \u03b8", "table x", "table y",
           "table cos \u03b8", "table sin \u03b8", "hue cos", "hue sin"},
          false,
          {"forward", "turn"},
          FactoryEnv::kMaxSteps,
          0.25,
          {"factory/scene.json"}};
}

void check(const EnvSpec& s, int attr_dim, int actions) {
  if (s.attr_dim() != attr_dim || int(s.action_labels.size()) != actions)
    throw std::logic_error("env spec of '" + s.name + "' disagrees with the environment");
}

}  // namespace

const std::vector<EnvSpec>& env_specs() {
  static const std::vector<EnvSpec> specs = [] {
    std::vector<EnvSpec> v = {simple_shapes_spec(), factory_spec()};
    check(v[0], shapes::kAttrDim, SimpleShapesEnv::kNumActions);
    check(v[1], FactoryEnv::kAttrDim, 2);
    return v;
  }();
  return specs;
}

const EnvSpec& env_spec(const std::string& name) {
  for (const auto& s : env_specs())
    if (s.name == name) return s;
  std::string known;
  for (const auto& s : env_specs()) known += (known.empty() ? "" : ", ") + s.name;
  throw std::invalid_argument("unknown environment '" + name + "' (known: " + known + ")");
}

const EnvSpec& env_spec(EnvId id) {
  for (const auto& s : env_specs())
    if (s.id == id) return s;
  throw std::logic_error("env_spec: an EnvId without a spec");
}

std::string EnvSpec::action_label(std::span<const float> action) const {
  if (action.empty()) return "";
  if (discrete_actions) {
    const int a = int(action[0]);
    return a >= 0 && a < int(action_labels.size()) ? action_labels[size_t(a)] : "";
  }
  std::string out;
  for (size_t i = 0; i < action.size() && i < action_labels.size(); ++i) {
    char value[32];
    std::snprintf(value, sizeof value, "%.2f", double(action[i]));
    out += (i ? ", " : "") + action_labels[i] + " " + value;
  }
  return out;
}

}  // namespace gwrl::envs
