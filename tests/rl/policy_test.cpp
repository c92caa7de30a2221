// The actor-critic policy: SB3 layout and init, distributions, and the hand-written
// backward pass checked against finite differences of the PPO loss.
#include "rl/policy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "rl/distributions.h"
#include "rl/flat_optimizer.h"
#include "rl/losses.h"

namespace gwrl::rl {
namespace {

TEST(OrthogonalInit, RowsOrColumnsAreOrthonormalTimesGain) {
  Rng rng(3);
  for (auto [rows, cols] : {std::pair{64, 11}, std::pair{7, 64}, std::pair{64, 64}}) {
    std::vector<float> w(rows * cols);
    orthogonal_init(w.data(), rows, cols, 2.0f, rng);
    const bool tall = rows >= cols;
    const int k = tall ? cols : rows, len = tall ? rows : cols;
    for (int a = 0; a < k; ++a)
      for (int b = 0; b < k; ++b) {
        double dot = 0;
        for (int i = 0; i < len; ++i)
          dot += tall ? double(w[i * cols + a]) * w[i * cols + b]
                      : double(w[a * cols + i]) * w[b * cols + i];
        EXPECT_NEAR(dot, a == b ? 4.0 : 0.0, 1e-4) << rows << "x" << cols;
      }
  }
}

TEST(Policy, Sb3LayoutAndInitialisation) {
  Rng rng(0);
  ActorCriticPolicy p(11, envs::ActionSpace{true, 7}, ppo_defaults().policy, rng);
  // pi: 11*64+64 + 64*64+64 ; vf: same ; action_net 64*7+7 ; value_net 64+1
  EXPECT_EQ(p.num_params(), size_t(2 * (11 * 64 + 64 + 64 * 64 + 64) + 64 * 7 + 7 + 64 + 1));
  const auto& info = p.param_info();
  EXPECT_EQ(info.front().name, "mlp_extractor.policy_net.0.weight");
  EXPECT_EQ(info[2].name, "mlp_extractor.policy_net.2.weight");
  for (const auto& pi : info) {
    if (pi.name.find(".bias") == std::string::npos) continue;
    for (size_t i = 0; i < pi.size; ++i) EXPECT_EQ(p.params()[pi.offset + i], 0.0f) << pi.name;
  }
  // Action head gain 0.01: its rows have norm 0.01 (7 <= 64 rows are orthonormal * gain).
  for (const auto& pi : info) {
    if (pi.name != "action_net.weight") continue;
    double sq = 0;
    for (int j = 0; j < 64; ++j) sq += std::pow(p.params()[pi.offset + j], 2);
    EXPECT_NEAR(std::sqrt(sq), 0.01, 1e-5);
  }
  Rng rng2(0);
  ActorCriticPolicy c(3, envs::ActionSpace{false, 2, -1, 1}, ppo_defaults().policy, rng2);
  EXPECT_EQ(c.param_info().back().name, "log_std");
  EXPECT_EQ(c.log_std()[0], 0.0f);
}

TEST(Distributions, CategoricalAndGaussian) {
  const float logits[3] = {1.0f, 2.0f, 0.5f};
  float lp[3];
  const float h = categorical_log_softmax(logits, 3, lp);
  double z = std::exp(1.0) + std::exp(2.0) + std::exp(0.5), hh = 0;
  for (int j = 0; j < 3; ++j) {
    EXPECT_NEAR(lp[j], logits[j] - std::log(z), 1e-6);
    hh -= std::exp(lp[j]) * lp[j];
  }
  EXPECT_NEAR(h, hh, 1e-6);
  EXPECT_EQ(categorical_argmax(logits, 3), 1);
  // Sampling frequencies follow the probabilities.
  Rng rng(1);
  int counts[3] = {0, 0, 0};
  for (int i = 0; i < 30000; ++i) ++counts[categorical_sample(lp, 3, rng)];
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(counts[j] / 30000.0, std::exp(lp[j]), 0.01);

  const float mean[2] = {0.5f, -1.0f}, log_std[2] = {0.0f, std::log(2.0f)}, a[2] = {1.0f, 0.0f};
  const double expect = -0.5 * 0.25 - 0.5 * std::log(2 * M_PI) +
                        (-0.5 * 0.25 - std::log(2.0) - 0.5 * std::log(2 * M_PI));
  EXPECT_NEAR(gaussian_log_prob(mean, log_std, a, 2), expect, 1e-5);
  EXPECT_NEAR(gaussian_entropy(log_std, 2), 1.0 + std::log(2 * M_PI) + std::log(2.0), 1e-5);
}

// Total PPO loss of a batch for the given parameters.
double ppo_total(const ActorCriticPolicy& p, const std::vector<float>& obs,
                 const std::vector<float>& actions, const std::vector<float>& old_lp,
                 const std::vector<float>& adv, const std::vector<float>& ret, int n,
                 const LossCoefficients& c, std::vector<float>* grad) {
  PolicyWorkspace ws;
  p.evaluate_actions(obs.data(), actions.data(), n, ws);
  std::vector<float> d_lp(n), d_h(n), d_v(n);
  const LossTerms t =
      ppo_loss(n, 1.0f / n, ws.log_prob.data(), old_lp.data(), adv.data(), ws.value.data(),
               ret.data(), ws.entropy.data(), c, d_lp.data(), d_h.data(), d_v.data());
  if (grad) {
    grad->assign(p.num_params(), 0.0f);
    p.backward(obs.data(), actions.data(), n, ws, d_lp.data(), d_h.data(), d_v.data(),
               grad->data());
  }
  return t.total(c.ent_coef, c.vf_coef);
}

void check_gradient(bool discrete) {
  Rng rng(7);
  PolicyConfig pc = ppo_defaults().policy;
  pc.pi_hidden = {8, 6};
  pc.vf_hidden = {5};
  const int obs_dim = 3, n = 6;
  const envs::ActionSpace space =
      discrete ? envs::ActionSpace{true, 4} : envs::ActionSpace{false, 2, -1, 1};
  ActorCriticPolicy p(obs_dim, space, pc, rng);
  // A larger action head than SB3's 0.01 gain, so the policy part is not negligible.
  for (auto& v : p.params()) v += 0.3f * rng.normal();
  std::vector<float> obs(n * obs_dim), actions(n * p.action_dim()), old_lp(n), adv(n), ret(n);
  for (auto& v : obs) v = rng.uniform(-1, 1);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < p.action_dim(); ++k)
      actions[i * p.action_dim() + k] = discrete ? float(rng.randint(0, 3)) : rng.uniform(-1, 1);
    adv[i] = rng.normal();
    ret[i] = rng.normal();
  }
  // Old log-probs near the current ones, so some ratios fall inside the clip and some out.
  {
    PolicyWorkspace ws;
    p.evaluate_actions(obs.data(), actions.data(), n, ws);
    for (int i = 0; i < n; ++i) old_lp[i] = ws.log_prob[i] + (i % 2 ? 0.05f : 0.5f) * rng.normal();
  }
  const LossCoefficients c{0.2f, 0.05f, 0.5f};
  std::vector<float> grad;
  ppo_total(p, obs, actions, old_lp, adv, ret, n, c, &grad);
  ActorCriticPolicy q = p;
  const double eps = 1e-2;
  double max_err = 0;
  for (size_t i = 0; i < p.num_params(); ++i) {
    const float orig = q.params()[i];
    q.params()[i] = orig + static_cast<float>(eps);
    const double up = ppo_total(q, obs, actions, old_lp, adv, ret, n, c, nullptr);
    q.params()[i] = orig - static_cast<float>(eps);
    const double down = ppo_total(q, obs, actions, old_lp, adv, ret, n, c, nullptr);
    q.params()[i] = orig;
    const double fd = (up - down) / (2 * eps);
    max_err = std::max(max_err, std::abs(fd - grad[i]) / (1e-2 + std::abs(fd)));
  }
  EXPECT_LT(max_err, 0.05) << (discrete ? "discrete" : "continuous");
}

TEST(Policy, BackwardMatchesFiniteDifferencesDiscrete) { check_gradient(true); }
TEST(Policy, BackwardMatchesFiniteDifferencesContinuous) { check_gradient(false); }

TEST(Policy, DeterministicActIsArgmaxOrMean) {
  Rng rng(2);
  ActorCriticPolicy p(2, envs::ActionSpace{false, 2, -1, 1}, ppo_defaults().policy, rng);
  const float obs[2] = {0.3f, -0.2f};
  PolicyWorkspace ws;
  float a[2], v, lp;
  p.act(obs, 1, true, rng, ws, a, &v, &lp);
  p.forward(obs, 1, ws);
  EXPECT_EQ(a[0], ws.head(0, 0));
  EXPECT_EQ(a[1], ws.head(0, 1));
  float v2;
  p.predict_values(obs, 1, ws, &v2);
  EXPECT_EQ(v, v2);
}

TEST(FlatOptimizer, AdamAndRmspropFirstStepsByHand) {
  std::vector<float> p{1.0f, -2.0f}, g{0.5f, -4.0f};
  FlatOptimizer adam(2, {FlatOptimizer::Kind::adam, 0.9, 0.999, 1e-5, 0.99});
  adam.step(p.data(), g.data(), 0.1);
  // Step 1: m_hat = g, v_hat = g^2 -> update lr * g / (|g| + eps).
  EXPECT_NEAR(p[0], 1.0f - 0.1f * 0.5f / (0.5f + 1e-5f), 1e-6);
  EXPECT_NEAR(p[1], -2.0f + 0.1f * 4.0f / (4.0f + 1e-5f), 1e-6);
  adam.step(p.data(), g.data(), 0.1);  // same gradient again: same step size
  EXPECT_NEAR(p[0], 1.0f - 2 * 0.1f * 0.5f / (0.5f + 1e-5f), 1e-5);

  std::vector<float> q{1.0f}, h{2.0f};
  FlatOptimizer rms(1, {FlatOptimizer::Kind::rmsprop, 0.9, 0.999, 1e-5, 0.99});
  rms.step(q.data(), h.data(), 0.01);
  // square_avg = 0.01 * 4 = 0.04, update 0.01 * 2 / (0.2 + 1e-5)
  EXPECT_NEAR(q[0], 1.0f - 0.01f * 2.0f / (0.2f + 1e-5f), 1e-6);
}

TEST(FlatOptimizer, ClipGradNorm) {
  std::vector<float> g{3.0f, 4.0f};
  EXPECT_NEAR(clip_grad_norm(g.data(), 2, 0.5), 5.0, 1e-9);
  EXPECT_NEAR(std::hypot(g[0], g[1]), 0.5, 1e-5);
  std::vector<float> small{0.1f, 0.0f};
  clip_grad_norm(small.data(), 2, 0.5);
  EXPECT_EQ(small[0], 0.1f);
}

}  // namespace
}  // namespace gwrl::rl
