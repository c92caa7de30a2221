// The Simple Shapes RL task (docs/design.md section 2, after the authors' environment): move and
// rotate a shape until it sits at the image centre pointing up. Discrete(7) actions,
// reward -||(x,y) - (16,16)|| - 10 arccos(cos theta), 100-step time limit.
#pragma once

#include "envs/env.h"
#include "envs/simple_shapes_state.h"

namespace gwrl::envs {

class SimpleShapesEnv final : public Env {
 public:
  static constexpr int kNumActions = 7;
  static constexpr int kMaxSteps = 100;
  static constexpr float kTargetX = 16, kTargetY = 16;

  std::string name() const override { return "simple-shapes"; }
  ActionSpace action_space() const override { return {true, kNumActions}; }
  int attr_dim() const override { return shapes::kAttrDim; }
  int image_size() const override { return shapes::kImageSize; }
  int max_steps() const override { return kMaxSteps; }

  Observation reset(uint64_t seed) override;
  StepResult step(std::span<const float> action) override;
  Observation observe() const override;
  std::vector<float> state() const override;
  std::vector<std::string> state_names() const override;
  void sample_dataset_item(Rng& rng, float* attr, uint8_t* image,
                           std::vector<float>* state) const override;
  void render_attributes(std::span<const float> attr, uint8_t* image) const override;
  std::unique_ptr<Env> clone() const override;

  // Starts an episode from a given state (tests, the dashboard).
  Observation reset_to(const shapes::ShapeState& s);
  const shapes::ShapeState& shape() const { return shape_; }
  int steps() const { return steps_; }

  // The task's reward and success test for a state.
  static float reward(const shapes::ShapeState& s);
  static bool at_goal(const shapes::ShapeState& s);

 private:
  Observation make_observation(bool with_image) const;

  shapes::ShapeState shape_;
  int steps_ = 0;
  bool started_ = false, done_ = false;
};

}  // namespace gwrl::envs
