// The interface every gwrl environment implements: Gymnasium-like reset/step, with an
// observation that carries both modalities (normalised attribute vector, RGB image).
// The image is rendered only when asked for, since most RL steps need just attributes.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "envs/env_spec.h"
#include "util/rng.h"

namespace gwrl::envs {

struct ActionSpace {
  bool discrete = true;
  int n = 0;          // discrete: number of actions; continuous: dimension of the box
  float low = -1.0f;  // continuous only: the box bounds, the same for every dimension
  float high = 1.0f;
};

struct Observation {
  std::vector<float> attr;     // [attr_dim], each value in [-1, 1]
  std::vector<uint8_t> image;  // [H, W, 3] RGB, row 0 at the top; empty unless rendered
};

struct StepResult {
  Observation obs;
  float reward = 0.0f;
  bool terminated = false;  // the task ended (success or failure): no bootstrapping
  bool truncated = false;   // the time limit hit: PPO bootstraps from obs
};

class Env {
 public:
  virtual ~Env() = default;

  virtual std::string name() const = 0;
  virtual ActionSpace action_space() const = 0;
  virtual int attr_dim() const = 0;
  virtual int image_size() const = 0;  // images are square: H = W = image_size()
  virtual int max_steps() const = 0;   // the time limit

  // Starts an episode from a state drawn with `seed`.
  virtual Observation reset(uint64_t seed) = 0;
  // Discrete spaces read the action index from action[0]; continuous ones are clipped to
  // the box here.
  virtual StepResult step(std::span<const float> action) = 0;
  // Whether reset/step fill Observation::image.
  void set_render(bool render) { render_ = render; }

  // The current state as an observation (both modalities, image always rendered).
  virtual Observation observe() const = 0;
  // The environment's raw state (class, positions, angles, colour...), for datasets and
  // the dashboard; `state_names()` labels each value.
  virtual std::vector<float> state() const = 0;
  virtual std::vector<std::string> state_names() const = 0;

  // Dataset sampling: draws a state the way the environment's dataset does (Factory keeps
  // only views with the table visible), writes its attributes, image and raw state.
  virtual void sample_dataset_item(Rng& rng, float* attr, uint8_t* image,
                                   std::vector<float>* state) const = 0;
  // The same draw for a state whose object is out of view, for environments whose spec
  // says object_can_leave_view; the others throw std::logic_error.
  virtual void sample_hidden_object_item(Rng& rng, float* attr, uint8_t* image,
                                         std::vector<float>* state) const;
  // Decodes an attribute vector (for example one a model produced) and renders it.
  virtual void render_attributes(std::span<const float> attr, uint8_t* image) const = 0;
  // Whether the object the attributes describe (Simple Shapes: the shape, always drawn;
  // Factory: the table) shows in the image of raw state `state` (as state() lays it out).
  // Deterministic: Factory re-renders the view. Not thread-safe, like rendering.
  virtual bool object_visible(std::span<const float> state) const {
    (void)state;
    return true;
  }
  // The share of each pixel of that image ([H, W], row 0 at the top) that shows the object,
  // in [0, 1]; false when the environment cannot tell (then `coverage` is untouched).
  // Deterministic and not thread-safe, like object_visible.
  virtual bool object_coverage(std::span<const float> state, float* coverage) const {
    (void)state;
    (void)coverage;
    return false;
  }

  virtual std::unique_ptr<Env> clone() const = 0;

  // The registered environment's facts (env_spec(name())); throws for an unregistered one.
  const EnvSpec& spec() const { return env_spec(name()); }

 protected:
  bool render_ = false;
};

// "simple-shapes" or "factory"; throws std::invalid_argument naming the known ones.
std::unique_ptr<Env> make_env(const std::string& name);
std::vector<std::string> env_names();

}  // namespace gwrl::envs
