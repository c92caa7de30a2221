// The Factory environment of docs/design.md section 3 (ours, replacing the paper's Webots world):
// a robot drives on a shop floor towards a coloured table, seen as a 128x128 camera image
// or as a 10-value attribute vector; continuous Box(2) actions (forward speed, turn).
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "envs/env.h"
#include "envs/factory_world.h"
#include "envs/raster_renderer.h"

namespace gwrl::envs {

// One instance renders into its own frame buffers, so it is not thread-safe even through
// const methods: give each thread its own clone().
class FactoryEnv final : public Env {
 public:
  static constexpr int kAttrDim = 10;
  static constexpr int kMaxSteps = 300;
  static constexpr float kStepLength = 0.05f;           // m per unit of action[0]
  static constexpr float kTurn = factory::kPi / 16.0f;  // rad per unit of action[1]
  static constexpr float kCollisionReward = -10000.0f;
  static constexpr float kResetHalfSide = 0.5f;     // robot starts in a 1 m square
  static constexpr float kMinTableDistance = 1.5f;  // at reset, centre to centre
  static constexpr float kAngleWeight = 10.0f;
  static constexpr int kDefaultSamples = 2;  // supersampling per axis

  explicit FactoryEnv(int samples = kDefaultSamples);

  std::string name() const override { return "factory"; }
  ActionSpace action_space() const override { return {false, 2, -1.0f, 1.0f}; }
  int attr_dim() const override { return kAttrDim; }
  int image_size() const override { return factory::kImageSize; }
  int max_steps() const override { return kMaxSteps; }

  Observation reset(uint64_t seed) override;
  StepResult step(std::span<const float> action) override;
  Observation observe() const override;
  std::vector<float> state() const override;
  std::vector<std::string> state_names() const override;
  void sample_hidden_object_item(Rng& rng, float* attr, uint8_t* image,
                                 std::vector<float>* state) const override;
  void sample_dataset_item(Rng& rng, float* attr, uint8_t* image,
                           std::vector<float>* state) const override;
  void render_attributes(std::span<const float> attr, uint8_t* image) const override;
  // Whether the table covers at least one output pixel of the view (re-rendered; every
  // dataset item passes, since sampling keeps only such views).
  bool object_visible(std::span<const float> state) const override;
  // The table's share of each pixel's supersamples (re-rendered).
  bool object_coverage(std::span<const float> state, float* coverage) const override;
  std::unique_ptr<Env> clone() const override;

  // Direct access to the world state (tests, tools); set_state restarts the step count.
  const factory::State& world_state() const { return state_; }
  // The state of a raw state vector (state_names() order); throws on a wrong length.
  static factory::State from_raw_state(std::span<const float> state);
  void set_state(const factory::State& s);
  // Renders the current view into rgb ([128, 128, 3], may be null); returns the number of
  // pixels showing the table.
  int render_view(uint8_t* rgb) const;

  // attr = [x_r/4, y_r/4, cos th_r, sin th_r, x_t/4, y_t/4, cos th_t, sin th_t,
  //         cos 2 pi h, sin 2 pi h]; decode inverts it (values are clamped to [-1, 1]).
  static void encode(const factory::State& s, float* attr);
  static factory::State decode(std::span<const float> attr);
  // -(robot-table distance) - 10 |angle between heading and robot->table| (rad).
  static float reward(const factory::State& s);
  // Draws a reset state (robot near the centre, table valid and >= 1.5 m away).
  static factory::State sample_reset_state(Rng& rng);

 private:
  // A dataset item whose table is in view or, if not table_in_view, out of it.
  void sample_item(Rng& rng, bool table_in_view, float* attr, uint8_t* image,
                   std::vector<float>* state) const;

  factory::State state_;
  int steps_ = 0;
  mutable RasterRenderer renderer_;
};

}  // namespace gwrl::envs
