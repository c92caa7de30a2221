// The spec of every environment (see env_spec.h), beside the constants of the
// environments themselves, so the two cannot drift.
#include "envs/env_spec.h"

#include <cstdio>
#include <stdexcept>

#include "envs/factory_env.h"
#include "envs/factory_world.h"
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
      // shapes::encode_attributes maps x, y over 18 px, size over 7 px and each colour
      // channel over 0..255 onto [-1, 1].
      {{"position", AttrQuantity::Kind::kValues, 0, 2, 18.0 / 2, 1, "px", {"x", "y"}},
       {"size", AttrQuantity::Kind::kValues, 2, 1, 7.0 / 2, 1, "px", {}},
       {"rotation", AttrQuantity::Kind::kAngle, 3, 2, 1, 1, "deg", {}},
       {"colour", AttrQuantity::Kind::kValues, 5, 3, 255.0 / 2, 1, "255", {}}},
      {},
      false,
      false};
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
          // FactoryEnv::encode: positions over the half hall; the table is symmetric under a
          // half turn; the hue angle is 2 pi h, so a turn is the hue circle.
          {{"robot", AttrQuantity::Kind::kPoint, 0, 2, factory::kHalfHall, 1, "m", {}},
           {"robot_heading", AttrQuantity::Kind::kAngle, 2, 2, 1, 1, "deg", {}},
           {"table", AttrQuantity::Kind::kPoint, 4, 2, factory::kHalfHall, 1, "m", {}},
           {"table_rotation", AttrQuantity::Kind::kAngle, 6, 2, 1, 0.5, "deg", {}},
           {"hue", AttrQuantity::Kind::kAngle, 8, 2, 1, 1, "deg", {}}},
          {"factory/scene.json"},
          true,
          true};
}

void check(const EnvSpec& s, int attr_dim, int actions) {
  if (s.attr_dim() != attr_dim || int(s.action_labels.size()) != actions)
    throw std::logic_error("env spec of '" + s.name + "' disagrees with the environment");
  for (const auto& q : s.attr_quantities)
    if (q.first < 0 || q.first + q.count > s.attr_continuous() ||
        (q.kind != AttrQuantity::Kind::kValues && q.count != 2) ||
        (!q.value_names.empty() && int(q.value_names.size()) != q.count))
      throw std::logic_error("env spec of '" + s.name + "': attribute quantity '" + q.name +
                             "' does not fit the attribute vector");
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

const AttrQuantity& EnvSpec::attr_quantity(const std::string& q) const {
  for (const auto& a : attr_quantities)
    if (a.name == q) return a;
  throw std::logic_error("env spec of '" + name + "' has no attribute quantity '" + q + "'");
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
