// Factory dynamics, reward, attribute coding and dataset sampling (docs/design.md section 3).
// Termination order within a step: success (robot within 0.15 m of the table footprint) is
// checked before collision, so a step that does both counts as success.
#include "envs/factory_env.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace gwrl::envs {

using factory::State;

namespace {

constexpr float kTwoPi = 2.0f * factory::kPi;
constexpr int kMaxDraws = 1000000;  // rejection-sampling guard; never reached in practice

float wrap_angle(float a, float period) {
  a = std::fmod(a, period);
  if (a < 0) a += period;
  return a >= period ? 0.0f : a;
}

void draw_table(Rng& rng, State& s) {
  s.table_rotation = rng.uniform(0.0f, factory::kPi);
  s.table_hue = rng.uniform();
  for (int i = 0; i < kMaxDraws; ++i) {
    s.table_x = rng.uniform(-factory::kHalfHall, factory::kHalfHall);
    s.table_y = rng.uniform(-factory::kHalfHall, factory::kHalfHall);
    if (factory::table_placement_valid(s.table_x, s.table_y, s.table_rotation)) return;
  }
  throw std::runtime_error("factory: could not place the table");
}

void check_finite(std::span<const float> v, const char* what) {
  for (float x : v)
    if (!std::isfinite(x)) throw std::invalid_argument(std::string("factory: non-finite ") + what);
}

}  // namespace

FactoryEnv::FactoryEnv(int samples) : renderer_(factory::kImageSize, samples) {}

State FactoryEnv::sample_reset_state(Rng& rng) {
  State s;
  s.robot_x = rng.uniform(-kResetHalfSide, kResetHalfSide);
  s.robot_y = rng.uniform(-kResetHalfSide, kResetHalfSide);
  s.robot_heading = rng.uniform(0.0f, kTwoPi);
  for (int i = 0; i < kMaxDraws; ++i) {
    draw_table(rng, s);
    if (std::hypot(s.table_x - s.robot_x, s.table_y - s.robot_y) >= kMinTableDistance) return s;
  }
  throw std::runtime_error("factory: could not place the table away from the robot");
}

Observation FactoryEnv::reset(uint64_t seed) {
  Rng rng(seed);
  set_state(sample_reset_state(rng));
  Observation obs;
  obs.attr.resize(kAttrDim);
  encode(state_, obs.attr.data());
  if (render_) {
    obs.image.resize(size_t(factory::kImageSize) * factory::kImageSize * 3);
    render_view(obs.image.data());
  }
  return obs;
}

void FactoryEnv::set_state(const State& s) {
  state_ = s;
  state_.robot_heading = wrap_angle(s.robot_heading, kTwoPi);
  state_.table_rotation = wrap_angle(s.table_rotation, factory::kPi);
  state_.table_hue = wrap_angle(s.table_hue, 1.0f);
  steps_ = 0;
}

float FactoryEnv::reward(const State& s) {
  const float dx = s.table_x - s.robot_x, dy = s.table_y - s.robot_y;
  const float distance = std::hypot(dx, dy);
  float angle = std::abs(std::atan2(dy, dx) - s.robot_heading);
  angle = std::fmod(angle, kTwoPi);
  if (angle > factory::kPi) angle = kTwoPi - angle;
  return -distance - kAngleWeight * angle;
}

StepResult FactoryEnv::step(std::span<const float> action) {
  if (action.size() != 2)
    throw std::invalid_argument("factory: an action has 2 values, got " +
                                std::to_string(action.size()));
  check_finite(action, "action");
  const float forward = std::clamp(action[0], -1.0f, 1.0f);
  const float turn = std::clamp(action[1], -1.0f, 1.0f);
  state_.robot_heading = wrap_angle(state_.robot_heading + turn * kTurn, kTwoPi);
  state_.robot_x += forward * kStepLength * std::cos(state_.robot_heading);
  state_.robot_y += forward * kStepLength * std::sin(state_.robot_heading);
  ++steps_;

  StepResult r;
  if (factory::robot_reached_table(state_)) {
    r.terminated = true;
    r.reward = reward(state_);
  } else if (factory::robot_collides(state_.robot_x, state_.robot_y)) {
    r.terminated = true;
    r.reward = kCollisionReward;
  } else {
    r.reward = reward(state_);
  }
  r.truncated = !r.terminated && steps_ >= kMaxSteps;
  r.obs.attr.resize(kAttrDim);
  encode(state_, r.obs.attr.data());
  if (render_) {
    r.obs.image.resize(size_t(factory::kImageSize) * factory::kImageSize * 3);
    render_view(r.obs.image.data());
  }
  return r;
}

int FactoryEnv::render_view(uint8_t* rgb) const { return factory::render(state_, renderer_, rgb); }

Observation FactoryEnv::observe() const {
  Observation obs;
  obs.attr.resize(kAttrDim);
  encode(state_, obs.attr.data());
  obs.image.resize(size_t(factory::kImageSize) * factory::kImageSize * 3);
  render_view(obs.image.data());
  return obs;
}

std::vector<float> FactoryEnv::state() const {
  return {state_.robot_x, state_.robot_y,        state_.robot_heading, state_.table_x,
          state_.table_y, state_.table_rotation, state_.table_hue};
}

std::vector<std::string> FactoryEnv::state_names() const {
  return {"robot_x", "robot_y",        "robot_heading", "table_x",
          "table_y", "table_rotation", "table_hue"};
}

void FactoryEnv::encode(const State& s, float* a) {
  const float scale = 1.0f / factory::kHalfHall;
  a[0] = s.robot_x * scale;
  a[1] = s.robot_y * scale;
  a[2] = std::cos(s.robot_heading);
  a[3] = std::sin(s.robot_heading);
  a[4] = s.table_x * scale;
  a[5] = s.table_y * scale;
  // The rotation lives in [0, pi) (the table is symmetric), so cos/sin of the angle itself
  // already tell every rotation apart; sin is never negative for real states.
  a[6] = std::cos(s.table_rotation);
  a[7] = std::sin(s.table_rotation);
  a[8] = std::cos(kTwoPi * s.table_hue);
  a[9] = std::sin(kTwoPi * s.table_hue);
}

State FactoryEnv::decode(std::span<const float> attr) {
  if (attr.size() != size_t(kAttrDim))
    throw std::invalid_argument("factory: an attribute vector has 10 values, got " +
                                std::to_string(attr.size()));
  check_finite(attr, "attribute");
  float a[kAttrDim];
  for (int i = 0; i < kAttrDim; ++i) a[i] = std::clamp(attr[size_t(i)], -1.0f, 1.0f);
  State s;
  s.robot_x = a[0] * factory::kHalfHall;
  s.robot_y = a[1] * factory::kHalfHall;
  s.robot_heading = wrap_angle(std::atan2(a[3], a[2]), kTwoPi);
  s.table_x = a[4] * factory::kHalfHall;
  s.table_y = a[5] * factory::kHalfHall;
  // A negative sine (only from a model's output) means the same table turned by pi.
  s.table_rotation = wrap_angle(std::atan2(a[7], a[6]), factory::kPi);
  s.table_hue = wrap_angle(std::atan2(a[9], a[8]) / kTwoPi, 1.0f);
  return s;
}

void FactoryEnv::sample_dataset_item(Rng& rng, float* attr, uint8_t* image,
                                     std::vector<float>* state) const {
  sample_item(rng, true, attr, image, state);
}

void FactoryEnv::sample_hidden_object_item(Rng& rng, float* attr, uint8_t* image,
                                           std::vector<float>* state) const {
  sample_item(rng, false, attr, image, state);
}

void FactoryEnv::sample_item(Rng& rng, bool table_in_view, float* attr, uint8_t* image,
                             std::vector<float>* state) const {
  State s;
  for (int i = 0; i < kMaxDraws; ++i) {
    draw_table(rng, s);
    // The robot anywhere it could be during an episode: not colliding, not at the table.
    do {
      s.robot_x = rng.uniform(-factory::kHalfHall, factory::kHalfHall);
      s.robot_y = rng.uniform(-factory::kHalfHall, factory::kHalfHall);
    } while (factory::robot_collides(s.robot_x, s.robot_y) || factory::robot_reached_table(s));
    s.robot_heading = rng.uniform(0.0f, kTwoPi);
    // The frustum test first: most views that cannot show the table need no render.
    const bool may_show = factory::table_may_be_visible(s);
    if (table_in_view && !may_show) continue;
    const bool shows = may_show && factory::render(s, renderer_, image) > 0;
    if (shows != table_in_view) continue;
    if (!may_show) factory::render(s, renderer_, image);
    if (attr) encode(s, attr);
    if (state)
      *state = {s.robot_x, s.robot_y,        s.robot_heading, s.table_x,
                s.table_y, s.table_rotation, s.table_hue};
    return;
  }
  throw std::runtime_error(std::string("factory: no view with the table ") +
                           (table_in_view ? "visible" : "out of view") + " found");
}

void FactoryEnv::render_attributes(std::span<const float> attr, uint8_t* image) const {
  factory::render(decode(attr), renderer_, image);
}

State FactoryEnv::from_raw_state(std::span<const float> v) {
  if (v.size() != 7)
    throw std::invalid_argument("factory: a raw state has 7 values, got " +
                                std::to_string(v.size()));
  check_finite(v, "state");
  return {v[0], v[1], v[2], v[3], v[4], v[5], v[6]};
}

bool FactoryEnv::object_visible(std::span<const float> state) const {
  const State s = from_raw_state(state);
  return factory::table_may_be_visible(s) && factory::render(s, renderer_, nullptr) > 0;
}

bool FactoryEnv::object_coverage(std::span<const float> state, float* coverage) const {
  const State s = from_raw_state(state);
  // Nothing is rendered for a view that cannot show the table; any other view is, and the
  // renderer's map is all zeros when no table sample came out.
  if (!factory::table_may_be_visible(s)) {
    std::fill(coverage, coverage + renderer_.size() * renderer_.size(), 0.0f);
    return true;
  }
  factory::render(s, renderer_, nullptr);
  renderer_.object_coverage(factory::kTableObject, coverage);
  return true;
}

std::unique_ptr<Env> FactoryEnv::clone() const {
  auto copy = std::make_unique<FactoryEnv>(renderer_.samples());
  copy->state_ = state_;
  copy->steps_ = steps_;
  copy->render_ = render_;
  return copy;
}

}  // namespace gwrl::envs
