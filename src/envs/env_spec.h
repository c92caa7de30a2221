// What an environment is, declared once: its attribute vector (names, the one-hot class
// block the models treat as a classification, what the values measure in which units), image size,
// action space and labels, time limit and the fraction of the dataset paired in the low data
// regime. models, experiment, rl and server read these facts here; the dashboard reads them through
// /api/options.
#pragma once

#include <span>
#include <string>
#include <vector>

namespace gwrl::envs {

// The environments gwrl knows; models pick their image architecture by it.
enum class EnvId { kSimpleShapes, kFactory };

// A quantity the continuous attribute values measure, in the environment's own units, for
// errors people can read (models' evaluation and latent probe). `first` indexes the
// continuous values (after the class block).
struct AttrQuantity {
  enum class Kind {
    kValues,  // `count` values, `scale` units per attribute unit; one error per value named
              // in `value_names`, or (none named) the mean over the values
    kPoint,   // a position (x, y), `scale` units per attribute unit
    kAngle,   // (cos a, sin a) of an angle of period `period_turns` turns, in degrees
  };
  std::string name;  // "x", "colour", "robot", "rotation"
  Kind kind;
  int first;
  int count;                             // kValues; 2 for kPoint and kAngle
  double scale = 1;                      // kValues, kPoint
  double period_turns = 1;               // kAngle: 1, or 1/2 for an axis (symmetric object)
  std::string unit;                      // "px", "255", "m", "deg"
  std::vector<std::string> value_names;  // kValues: a name per value, or none
};

struct EnvSpec {
  EnvId id;
  std::string name;   // CLI and config name: "simple-shapes" | "factory"
  std::string label;  // for people: "Simple Shapes"
  int image_size;     // images are [image_size, image_size, 3] RGB
  // The normalised attribute vector: `attr_classes` one-hot class values first, then
  // continuous values in [-1, 1]; one name per value.
  int attr_classes;
  std::vector<std::string> attr_names;
  bool discrete_actions;
  // Discrete: one label per action index; continuous: one per dimension of the box.
  std::vector<std::string> action_labels;
  int max_steps;
  // The low regime pairs this fraction of the training items (the paper: 1/100 Simple
  // Shapes, 1/4 Factory).
  double low_paired_fraction;
  // What the continuous values measure, in report order.
  std::vector<AttrQuantity> attr_quantities;
  // The embedded files (envs/assets.h) the environment is built from, e.g. the Factory
  // scene: a dataset's stage hash includes their digests, so editing them renders anew.
  std::vector<std::string> assets;
  // Whether Env::object_coverage maps the object's pixels (Factory: the table), which the
  // VAE's object_weight needs; an experiment config with that weight is refused without it.
  bool maps_object_pixels;
  // Whether a state can leave the object out of view (Factory: the table behind the
  // camera), so that a dataset may hold such items (Env::sample_hidden_object_item, the
  // dataset's out_of_view); a config asking for them is refused without it.
  bool object_can_leave_view;

  int attr_dim() const { return int(attr_names.size()); }
  int attr_continuous() const { return attr_dim() - attr_classes; }
  // Throws std::logic_error for a name the environment does not declare.
  const AttrQuantity& attr_quantity(const std::string& name) const;
  // "x+1" for a discrete action, "forward 0.50, turn -0.20" for a continuous one.
  std::string action_label(std::span<const float> action) const;
};

// Every environment, in registry order.
const std::vector<EnvSpec>& env_specs();
// Throws std::invalid_argument naming the known environments.
const EnvSpec& env_spec(const std::string& name);
const EnvSpec& env_spec(EnvId id);

}  // namespace gwrl::envs
