// A tiny deterministic environment for RL tests: the observation is (x, t / T) with x = +-1
// drawn each step; discrete (2 actions: reward 1 when the action is x's sign, else 0, and a
// wrong action terminates when `terminate_on_wrong`) or continuous (reward -(a - x)^2).
// Episodes truncate after T steps.
#pragma once

#include <algorithm>
#include <cmath>
#include <memory>

#include "envs/env.h"

namespace gwrl::rl::testing {

class SignEnv : public envs::Env {
 public:
  SignEnv(bool discrete, int max_steps = 10, bool terminate_on_wrong = false)
      : discrete_(discrete), max_steps_(max_steps), terminate_on_wrong_(terminate_on_wrong) {}

  std::string name() const override { return "sign"; }
  envs::ActionSpace action_space() const override {
    return discrete_ ? envs::ActionSpace{true, 2, -1, 1} : envs::ActionSpace{false, 1, -1, 1};
  }
  int attr_dim() const override { return 2; }
  int image_size() const override { return 2; }
  int max_steps() const override { return max_steps_; }

  envs::Observation reset(uint64_t seed) override {
    rng_ = Rng(seed);
    t_ = 0;
    draw();
    return observe();
  }
  envs::StepResult step(std::span<const float> action) override {
    envs::StepResult r;
    bool wrong = false;
    if (discrete_) {
      const int a = static_cast<int>(action[0]);
      wrong = (a == 1) != (x_ > 0);
      r.reward = wrong ? 0.0f : 1.0f;
    } else {
      const float a = std::clamp(action[0], -1.0f, 1.0f);
      r.reward = -(a - x_) * (a - x_);
    }
    ++t_;
    draw();
    r.terminated = terminate_on_wrong_ && wrong;
    r.truncated = !r.terminated && t_ >= max_steps_;
    r.obs = observe();
    return r;
  }
  envs::Observation observe() const override {
    envs::Observation o;
    o.attr = {x_, static_cast<float>(t_) / max_steps_};
    if (render_) o.image.assign(2 * 2 * 3, x_ > 0 ? 255 : 0);
    return o;
  }
  std::vector<float> state() const override { return {x_, static_cast<float>(t_)}; }
  std::vector<std::string> state_names() const override { return {"x", "t"}; }
  void sample_dataset_item(Rng& rng, float* attr, uint8_t* image,
                           std::vector<float>* state) const override {
    attr[0] = rng.uniform() < 0.5f ? -1.0f : 1.0f;
    attr[1] = 0.0f;
    std::fill(image, image + 12, attr[0] > 0 ? 255 : 0);
    if (state) *state = {attr[0], 0.0f};
  }
  void render_attributes(std::span<const float> attr, uint8_t* image) const override {
    std::fill(image, image + 12, attr[0] > 0 ? 255 : 0);
  }
  std::unique_ptr<envs::Env> clone() const override { return std::make_unique<SignEnv>(*this); }

 private:
  void draw() { x_ = rng_.uniform() < 0.5f ? -1.0f : 1.0f; }

  bool discrete_;
  int max_steps_;
  bool terminate_on_wrong_;
  Rng rng_{0};
  int t_ = 0;
  float x_ = 1.0f;
};

}  // namespace gwrl::rl::testing
