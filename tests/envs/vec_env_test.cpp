// VecEnv: automatic reset that keeps the terminal observation, episode statistics and
// reproducibility.
#include <gtest/gtest.h>

#include <cmath>

#include "envs/simple_shapes.h"
#include "envs/vec_env.h"

namespace gwrl::envs {
namespace {

TEST(VecEnv, AutoResetKeepsTerminalObservation) {
  SimpleShapesEnv proto;
  VecEnv vec(proto, 3, 5);
  vec.set_render(true);
  EXPECT_EQ(vec.action_width(), 1);
  std::vector<Observation> obs = vec.reset();
  ASSERT_EQ(obs.size(), 3u);
  const std::vector<float> noop(3, 0.0f);  // no-op: the state never changes
  std::vector<float> rewards(3);
  for (int t = 1; t <= 100; ++t) {
    const std::vector<Observation> before = obs;
    VecStepResult r = vec.step(noop);
    for (int i = 0; i < 3; ++i) {
      if (t == 1) rewards[size_t(i)] = r.rewards[size_t(i)];
      ASSERT_FALSE(r.terminated[size_t(i)]);  // none of these three starts at the goal
      ASSERT_EQ(r.truncated[size_t(i)], t == 100);
      if (t < 100) {
        EXPECT_TRUE(r.terminal_obs[size_t(i)].attr.empty());
        EXPECT_EQ(r.obs[size_t(i)].attr, before[size_t(i)].attr);
      } else {
        // The last observation of the episode is kept, with its image; obs is the next
        // episode's first one.
        EXPECT_EQ(r.terminal_obs[size_t(i)].attr, before[size_t(i)].attr);
        EXPECT_EQ(r.terminal_obs[size_t(i)].image, before[size_t(i)].image);
        EXPECT_NE(r.obs[size_t(i)].attr, before[size_t(i)].attr);
        EXPECT_EQ(r.obs[size_t(i)].image.size(), 32u * 32 * 3);
        EXPECT_EQ(r.episode_lengths[size_t(i)], 100);
        EXPECT_NEAR(r.episode_returns[size_t(i)], 100.0 * rewards[size_t(i)], 1e-2);
      }
    }
    obs = r.obs;
  }
  EXPECT_EQ(vec.episodes_finished(), 3);
}

TEST(VecEnv, TerminationResetsToo) {
  SimpleShapesEnv proto;
  VecEnv vec(proto, 2, 0);
  vec.reset();
  dynamic_cast<SimpleShapesEnv&>(vec.env(1)).reset_to([] {
    shapes::ShapeState s;
    s.x = 17;
    s.y = 16;
    return s;
  }());
  const std::vector<float> actions = {0.0f, 3.0f};  // copy 1 moves onto the goal
  const VecStepResult r = vec.step(actions);
  EXPECT_FALSE(r.done(0));
  EXPECT_TRUE(r.terminated[1]);
  EXPECT_FALSE(r.truncated[1]);
  EXPECT_EQ(r.episode_lengths[1], 1);
  EXPECT_FLOAT_EQ(r.rewards[1], 0.0f);
  EXPECT_FALSE(r.terminal_obs[1].attr.empty());
  EXPECT_TRUE(r.terminal_obs[1].image.empty());  // rendering is off
  EXPECT_EQ(dynamic_cast<SimpleShapesEnv&>(vec.env(1)).steps(), 0);  // a fresh episode
}

TEST(VecEnv, SameSeedSameRollout) {
  SimpleShapesEnv proto;
  VecEnv a(proto, 4, 77), b(proto, 4, 77), c(proto, 4, 78);
  auto oa = a.reset(), ob = b.reset(), oc = c.reset();
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(oa[i].attr, ob[i].attr);
  EXPECT_NE(oa[0].attr, oc[0].attr);
  EXPECT_NE(oa[0].attr, oa[1].attr);  // copies start from different states
  Rng rng(1);
  for (int t = 0; t < 250; ++t) {
    std::vector<float> act(4);
    for (auto& x : act) x = float(rng.randint(0, 6));
    const VecStepResult ra = a.step(act), rb = b.step(act);
    ASSERT_EQ(ra.rewards, rb.rewards);
    for (size_t i = 0; i < 4; ++i) ASSERT_EQ(ra.obs[i].attr, rb.obs[i].attr);
  }
  EXPECT_THROW(a.step(std::vector<float>(3, 0.0f)), std::invalid_argument);
  EXPECT_THROW(VecEnv(proto, 0, 0), std::invalid_argument);
}

}  // namespace
}  // namespace gwrl::envs
