// Simple Shapes environment: dynamics, reward and termination as docs/design.md section 2.
#include "envs/simple_shapes.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "envs/simple_shapes_render.h"

namespace gwrl::envs {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kRotationStep = std::numbers::pi / 32.0;

float wrap(double theta) {
  double t = std::fmod(theta, kTwoPi);
  if (t < 0) t += kTwoPi;
  const auto f = float(t);
  return f < float(kTwoPi) ? f : 0.0f;
}

// The angle between the shape's tip and "up", in [0, pi].
double tip_angle(const shapes::ShapeState& s) {
  return std::acos(std::clamp(std::cos(double(s.theta)), -1.0, 1.0));
}

}  // namespace

float SimpleShapesEnv::reward(const shapes::ShapeState& s) {
  const double dist = std::hypot(double(s.x) - kTargetX, double(s.y) - kTargetY);
  return float(-dist - 10.0 * tip_angle(s));
}

bool SimpleShapesEnv::at_goal(const shapes::ShapeState& s) {
  return s.x == kTargetX && s.y == kTargetY && tip_angle(s) < kRotationStep;
}

Observation SimpleShapesEnv::reset(uint64_t seed) {
  Rng rng(seed);
  return reset_to(shapes::sample_state(rng));
}

Observation SimpleShapesEnv::reset_to(const shapes::ShapeState& s) {
  shape_ = s;
  steps_ = 0;
  started_ = true;
  done_ = false;
  return make_observation(render_);
}

StepResult SimpleShapesEnv::step(std::span<const float> action) {
  if (!started_) throw std::logic_error("simple-shapes: step() before reset()");
  if (done_) throw std::logic_error("simple-shapes: step() after the episode ended; reset() first");
  if (action.empty()) throw std::invalid_argument("simple-shapes: empty action");
  const float a = action[0];
  if (!(a >= 0 && a < kNumActions) || a != std::floor(a))
    throw std::invalid_argument("simple-shapes: action must be an integer 0..6, got " +
                                std::to_string(a));
  auto move = [](float v, int delta) {
    return std::clamp(v + float(delta), float(shapes::kMinPos), float(shapes::kMaxPos));
  };
  switch (int(a)) {
    case 0:
      break;
    case 1:
      shape_.x = move(shape_.x, +1);
      break;
    case 2:
      shape_.y = move(shape_.y, +1);
      break;
    case 3:
      shape_.x = move(shape_.x, -1);
      break;
    case 4:
      shape_.y = move(shape_.y, -1);
      break;
    case 5:
      shape_.theta = wrap(double(shape_.theta) + kRotationStep);
      break;
    case 6:
      shape_.theta = wrap(double(shape_.theta) - kRotationStep);
      break;
  }
  ++steps_;
  StepResult r;
  r.reward = reward(shape_);
  r.terminated = at_goal(shape_);
  r.truncated = !r.terminated && steps_ >= kMaxSteps;
  done_ = r.terminated || r.truncated;
  r.obs = make_observation(render_);
  return r;
}

Observation SimpleShapesEnv::make_observation(bool with_image) const {
  Observation o;
  o.attr.resize(shapes::kAttrDim);
  shapes::encode_attributes(shape_, o.attr.data());
  if (with_image) {
    o.image.resize(size_t(shapes::kImageSize) * shapes::kImageSize * 3);
    shapes::render_shape(shape_, shapes::kImageSize, o.image.data());
  }
  return o;
}

Observation SimpleShapesEnv::observe() const { return make_observation(true); }

std::vector<float> SimpleShapesEnv::state() const {
  std::vector<float> v(shapes::kStateDim);
  shapes::state_to_vector(shape_, v.data());
  return v;
}

std::vector<std::string> SimpleShapesEnv::state_names() const {
  return {"class", "x", "y", "size", "theta", "r", "g", "b"};
}

void SimpleShapesEnv::sample_dataset_item(Rng& rng, float* attr, uint8_t* image,
                                          std::vector<float>* state) const {
  const shapes::ShapeState s = shapes::sample_state(rng);
  shapes::encode_attributes(s, attr);
  shapes::render_shape(s, shapes::kImageSize, image);
  if (state) {
    state->resize(shapes::kStateDim);
    shapes::state_to_vector(s, state->data());
  }
}

void SimpleShapesEnv::render_attributes(std::span<const float> attr, uint8_t* image) const {
  shapes::render_shape(shapes::decode_attributes(attr), shapes::kImageSize, image);
}

std::unique_ptr<Env> SimpleShapesEnv::clone() const {
  return std::make_unique<SimpleShapesEnv>(*this);
}

}  // namespace gwrl::envs
