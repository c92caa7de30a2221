// The Simple Shapes RL task: actions, reward, termination, truncation, determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "envs/simple_shapes.h"

namespace gwrl::envs {
namespace {

constexpr double kPi = std::numbers::pi;
using shapes::ShapeState;

ShapeState at(float x, float y, float theta) {
  ShapeState s;
  s.cls = 1;
  s.x = x;
  s.y = y;
  s.size = 10;
  s.theta = theta;
  return s;
}

StepResult act(SimpleShapesEnv& env, int a) {
  const float f = float(a);
  return env.step(std::span<const float>(&f, 1));
}

TEST(SimpleShapesEnv, Interface) {
  auto env = make_env("simple-shapes");
  EXPECT_EQ(env->name(), "simple-shapes");
  EXPECT_TRUE(env->action_space().discrete);
  EXPECT_EQ(env->action_space().n, 7);
  EXPECT_EQ(env->attr_dim(), 11);
  EXPECT_EQ(env->image_size(), 32);
  EXPECT_EQ(env->max_steps(), 100);
  EXPECT_EQ(env->state_names().size(), 8u);
  EXPECT_THROW(make_env("no-such-env"), std::invalid_argument);
}

TEST(SimpleShapesEnv, RewardOnHandMadeStates) {
  EXPECT_FLOAT_EQ(SimpleShapesEnv::reward(at(16, 16, 0)), 0.0f);
  EXPECT_FLOAT_EQ(SimpleShapesEnv::reward(at(19, 20, float(kPi))), float(-5 - 10 * kPi));
  EXPECT_FLOAT_EQ(SimpleShapesEnv::reward(at(16, 13, float(1.5 * kPi))), float(-3 - 5 * kPi));
  EXPECT_NEAR(SimpleShapesEnv::reward(at(16, 16, float(2 * kPi - 0.1))), -1.0, 1e-4);
  EXPECT_TRUE(SimpleShapesEnv::at_goal(at(16, 16, float(kPi / 64))));
  EXPECT_TRUE(SimpleShapesEnv::at_goal(at(16, 16, float(2 * kPi - kPi / 64))));
  EXPECT_FALSE(SimpleShapesEnv::at_goal(at(16, 16, float(kPi / 16))));
  EXPECT_FALSE(SimpleShapesEnv::at_goal(at(17, 16, 0)));
}

TEST(SimpleShapesEnv, ActionsMoveAndRotate) {
  SimpleShapesEnv env;
  env.reset_to(at(10, 10, 1.0f));
  act(env, 1);
  EXPECT_EQ(env.shape().x, 11);
  act(env, 2);
  EXPECT_EQ(env.shape().y, 11);
  act(env, 3);
  act(env, 3);
  EXPECT_EQ(env.shape().x, 9);
  act(env, 4);
  EXPECT_EQ(env.shape().y, 10);
  act(env, 5);
  EXPECT_NEAR(env.shape().theta, 1.0 + kPi / 32, 1e-6);
  act(env, 6);
  act(env, 6);
  EXPECT_NEAR(env.shape().theta, 1.0 - kPi / 32, 1e-6);
  act(env, 0);
  EXPECT_EQ(env.shape().x, 9);
  EXPECT_EQ(env.steps(), 9);
  // Positions are clipped to the sampling range; theta wraps into [0, 2 pi).
  env.reset_to(at(24, 7, 0.01f));
  act(env, 1);
  act(env, 4);
  EXPECT_EQ(env.shape().x, 24);
  EXPECT_EQ(env.shape().y, 7);
  act(env, 6);
  EXPECT_NEAR(env.shape().theta, 0.01 - kPi / 32 + 2 * kPi, 1e-5);
  EXPECT_THROW(act(env, 7), std::invalid_argument);
  EXPECT_THROW(act(env, -1), std::invalid_argument);
  const float half = 2.5f;
  EXPECT_THROW(env.step(std::span<const float>(&half, 1)), std::invalid_argument);
}

TEST(SimpleShapesEnv, TerminatesAtTheGoal) {
  SimpleShapesEnv env;
  env.reset_to(at(17, 16, float(kPi / 32 + 0.01)));
  StepResult r = act(env, 3);  // to (16, 16), angle still above pi/32
  EXPECT_FALSE(r.terminated);
  EXPECT_FLOAT_EQ(r.reward, float(-10 * (kPi / 32 + 0.01)));
  r = act(env, 6);
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(r.truncated);
  EXPECT_NEAR(r.reward, -0.1, 1e-5);
  EXPECT_THROW(act(env, 0), std::logic_error);  // the episode is over
}

TEST(SimpleShapesEnv, TruncatesAfter100Steps) {
  SimpleShapesEnv env;
  env.reset_to(at(7, 7, float(kPi)));
  for (int t = 1; t <= 100; ++t) {
    const StepResult r = act(env, 0);
    EXPECT_FLOAT_EQ(r.reward, float(-std::sqrt(162.0) - 10 * kPi));
    EXPECT_FALSE(r.terminated);
    EXPECT_EQ(r.truncated, t == 100) << "step " << t;
  }
  EXPECT_THROW(act(env, 0), std::logic_error);
}

TEST(SimpleShapesEnv, RendersOnlyWhenAsked) {
  SimpleShapesEnv env;
  Observation o = env.reset(1);
  EXPECT_EQ(o.attr.size(), 11u);
  EXPECT_TRUE(o.image.empty());
  EXPECT_EQ(env.observe().image.size(), 32u * 32 * 3);
  env.set_render(true);
  o = env.reset(1);
  EXPECT_EQ(o.image, env.observe().image);
  const StepResult r = act(env, 1);
  EXPECT_EQ(r.obs.image, env.observe().image);
}

TEST(SimpleShapesEnv, SameSeedSameEpisode) {
  SimpleShapesEnv a, b, c;
  a.set_render(true);
  b.set_render(true);
  EXPECT_EQ(a.reset(42).image, b.reset(42).image);
  c.reset(43);
  EXPECT_NE(a.state(), c.state());
  Rng ra(9), rb(9);
  for (int t = 0; t < 100; ++t) {
    const StepResult x = act(a, int(ra.randint(0, 6)));
    const StepResult y = act(b, int(rb.randint(0, 6)));
    ASSERT_EQ(x.reward, y.reward);
    ASSERT_EQ(x.obs.attr, y.obs.attr);
    ASSERT_EQ(x.obs.image, y.obs.image);
    if (x.terminated || x.truncated) break;
  }
  auto clone = a.clone();
  EXPECT_EQ(clone->state(), a.state());
}

}  // namespace
}  // namespace gwrl::envs
