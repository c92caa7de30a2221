// GAE, returns and the PPO / A2C losses against hand computations.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "rl/losses.h"
#include "rl/rollout_buffer.h"

namespace gwrl::rl {
namespace {

TEST(Gae, TerminatedTruncatedAndOngoingEpisodes) {
  // Two envs, 4 steps, layout [t, e]. Env 0: episode A = steps 0-1 ends terminated (so
  // step 2 starts a new episode), episode B = steps 2-3 ends truncated (its reward 4
  // already holds + gamma V(terminal obs)), so dones[0] = 1. Env 1 never ends.
  const float gamma = 0.9f, lambda = 0.8f;
  const std::vector<float> rewards{1, 1, 2, 1, 3, 1, 4, 1};
  const std::vector<float> values{0.5f, 0, 1.0f, 0, 1.5f, 0, 2.0f, 0};
  const std::vector<uint8_t> starts{1, 0, 0, 0, 1, 0, 0, 0};
  const std::vector<float> last_values{10.0f, 5.0f};
  const std::vector<uint8_t> dones{1, 0};
  std::vector<float> adv(8), ret(8);
  compute_gae(4, 2, rewards.data(), values.data(), starts.data(), last_values.data(), dones.data(),
              gamma, lambda, adv.data(), ret.data());
  // Env 0 by hand:
  //  t=3: done, delta = 4 - 2 = 2, A = 2
  //  t=2: delta = 3 + 0.9*2 - 1.5 = 3.3, A = 3.3 + 0.72*2 = 4.74
  //  t=1: next step starts an episode: delta = 2 - 1 = 1, A = 1
  //  t=0: delta = 1 + 0.9*1 - 0.5 = 1.4, A = 1.4 + 0.72*1 = 2.12
  const float a0[4] = {2.12f, 1.0f, 4.74f, 2.0f};
  const float v0[4] = {0.5f, 1.0f, 1.5f, 2.0f};
  // Env 1 (V = 0, bootstrap 5): A3 = 1 + 4.5 = 5.5, A_t = 1 + 0.72 A_{t+1}.
  const float a1[4] = {4.291264f, 4.5712f, 4.96f, 5.5f};
  for (int t = 0; t < 4; ++t) {
    EXPECT_NEAR(adv[t * 2], a0[t], 1e-5) << "env 0, t " << t;
    EXPECT_NEAR(ret[t * 2], a0[t] + v0[t], 1e-5) << "env 0, t " << t;
    EXPECT_NEAR(adv[t * 2 + 1], a1[t], 1e-5) << "env 1, t " << t;
    EXPECT_NEAR(ret[t * 2 + 1], a1[t], 1e-5) << "env 1, t " << t;
  }
}

TEST(Gae, BufferMatchesTheFreeFunctionAndChecksFullness) {
  RolloutBuffer buf(2, 1, 1, 1);
  const float no[1] = {0};
  const uint8_t d[1] = {0};
  EXPECT_THROW(buf.compute_returns_and_advantage(no, d, 0.9f, 0.9f), std::logic_error);
  for (int t = 0; t < 2; ++t) {
    buf.obs_slot()[0] = 0;
    buf.action_slot()[0] = 0;
    buf.reward_slot()[0] = 1.0f;
    buf.value_slot()[0] = 0.5f;
    buf.log_prob_slot()[0] = 0;
    buf.episode_start_slot()[0] = t == 0;
    buf.commit();
  }
  EXPECT_THROW(buf.commit(), std::logic_error);
  const float last[1] = {2.0f};
  buf.compute_returns_and_advantage(last, d, 0.5f, 1.0f);
  // t=1: delta = 1 + 0.5*2 - 0.5 = 1.5; t=0: delta = 1 + 0.25 - 0.5 = 0.75, A = 0.75 + 0.75
  EXPECT_NEAR(buf.advantages()[1], 1.5f, 1e-6);
  EXPECT_NEAR(buf.advantages()[0], 1.5f, 1e-6);
  EXPECT_NEAR(buf.returns()[0], 2.0f, 1e-6);
}

TEST(ExplainedVariance, PerfectConstantAndNan) {
  const float y[4] = {1, 2, 3, 4};
  EXPECT_NEAR(explained_variance(y, y, 4), 1.0, 1e-12);
  const float mean[4] = {2.5f, 2.5f, 2.5f, 2.5f};
  EXPECT_NEAR(explained_variance(mean, y, 4), 0.0, 1e-12);
  EXPECT_TRUE(std::isnan(explained_variance(y, mean, 4)));
}

TEST(PpoLoss, ClippedSurrogateByHand) {
  // Ratios 1.1 (inside the clip), 1.5 with A > 0 (clipped term is the min: no gradient),
  // 0.5 with A > 0 (unclipped is the min), 1.5 with A < 0 (unclipped is the min).
  const float ratios[4] = {1.1f, 1.5f, 0.5f, 1.5f};
  const float adv[4] = {2, 1, 1, -1};
  float old_lp[4], lp[4];
  for (int i = 0; i < 4; ++i) {
    old_lp[i] = -1.0f;
    lp[i] = old_lp[i] + std::log(ratios[i]);
  }
  const float values[4] = {1, 2, 3, 4}, returns[4] = {1.5f, 2, 2, 5}, entropy[4] = {1, 1, 2, 2};
  LossCoefficients c{0.2f, 0.01f, 0.5f};
  float d_lp[4], d_ent[4], d_v[4];
  const LossTerms t =
      ppo_loss(4, 0.25f, lp, old_lp, adv, values, returns, entropy, c, d_lp, d_ent, d_v);
  // min terms: 2.2, 1.2, 0.5, -1.5 -> policy loss -(2.4)/4
  EXPECT_NEAR(t.policy_loss, -0.6, 1e-6);
  EXPECT_NEAR(t.clip_fraction, 0.75, 1e-12);
  double kl = 0;
  for (float r : ratios) kl += (r - 1.0) - std::log(static_cast<double>(r));
  EXPECT_NEAR(t.approx_kl, kl / 4, 1e-6);
  EXPECT_NEAR(t.value_loss, (0.25 + 0 + 1 + 1) / 4.0, 1e-6);
  EXPECT_NEAR(t.entropy_loss, -1.5, 1e-6);
  EXPECT_NEAR(t.total(0.01, 0.5), -0.6 - 0.015 + 0.28125, 1e-6);
  // d(-min)/dlogp = -A r / n where the unclipped term is the min.
  EXPECT_NEAR(d_lp[0], -2.2f / 4, 1e-6);
  EXPECT_EQ(d_lp[1], 0.0f);
  EXPECT_NEAR(d_lp[2], -0.5f / 4, 1e-6);
  EXPECT_NEAR(d_lp[3], 1.5f / 4, 1e-6);
  const float dv[4] = {-0.125f, 0, 0.25f, -0.25f};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(d_v[i], dv[i], 1e-6);
    EXPECT_NEAR(d_ent[i], -0.0025f, 1e-9);
  }
}

TEST(PpoLoss, ChunksAddUpToTheWholeMinibatch) {
  const float lp[4] = {-0.9f, -1.2f, -0.3f, -2.0f}, old_lp[4] = {-1, -1, -1, -1};
  const float adv[4] = {0.5f, -1, 2, -0.2f}, v[4] = {0, 1, 2, 3}, ret[4] = {1, 1, 1, 1};
  const float h[4] = {1, 1, 1, 1};
  float a[4], b[4], cc[4];
  LossCoefficients c;
  const LossTerms whole = ppo_loss(4, 0.25f, lp, old_lp, adv, v, ret, h, c, a, b, cc);
  LossTerms parts = ppo_loss(2, 0.25f, lp, old_lp, adv, v, ret, h, c, a, b, cc);
  parts += ppo_loss(2, 0.25f, lp + 2, old_lp + 2, adv + 2, v + 2, ret + 2, h + 2, c, a, b, cc);
  EXPECT_NEAR(parts.policy_loss, whole.policy_loss, 1e-6);
  EXPECT_NEAR(parts.value_loss, whole.value_loss, 1e-6);
  EXPECT_NEAR(parts.approx_kl, whole.approx_kl, 1e-6);
}

TEST(A2cLoss, ByHand) {
  const float lp[2] = {-1, -2}, adv[2] = {2, -0.5f}, v[2] = {1, 0}, ret[2] = {0, 2},
              h[2] = {0.5f, 1.5f};
  LossCoefficients c{0.2f, 0.1f, 0.5f};
  float d_lp[2], d_ent[2], d_v[2];
  const LossTerms t = a2c_loss(2, 0.5f, lp, adv, v, ret, h, c, d_lp, d_ent, d_v);
  // -mean(A logp) = -(-2 + 1) / 2
  EXPECT_NEAR(t.policy_loss, 0.5, 1e-6);
  EXPECT_NEAR(t.value_loss, (1 + 4) / 2.0, 1e-6);
  EXPECT_NEAR(t.entropy_loss, -1.0, 1e-6);
  EXPECT_NEAR(t.total(0.1, 0.5), 0.5 - 0.1 + 1.25, 1e-6);
  EXPECT_NEAR(d_lp[0], -1.0f, 1e-6);
  EXPECT_NEAR(d_lp[1], 0.25f, 1e-6);
  EXPECT_NEAR(d_v[0], 0.5f, 1e-6);   // 0.5 * 2 * (1 - 0) / 2
  EXPECT_NEAR(d_v[1], -1.0f, 1e-6);  // 0.5 * 2 * (0 - 2) / 2
  EXPECT_NEAR(d_ent[0], -0.05f, 1e-7);
}

TEST(Advantages, NormalisedWithUnbiasedStd) {
  float a[3] = {1, 2, 3};
  normalize_advantages(a, 3);  // mean 2, unbiased std 1
  EXPECT_NEAR(a[0], -1.0f, 1e-6);
  EXPECT_NEAR(a[1], 0.0f, 1e-6);
  EXPECT_NEAR(a[2], 1.0f, 1e-6);
  float one[1] = {1};
  EXPECT_THROW(normalize_advantages(one, 1), std::invalid_argument);
}

}  // namespace
}  // namespace gwrl::rl
