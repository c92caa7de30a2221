// Adam / AdamW / RMSprop steps against values computed by hand from the torch.optim update
// rules; gradient clipping; learning-rate schedules.
#include "nn/optim.h"

#include <gtest/gtest.h>

#include <cmath>

namespace gwrl::nn {
namespace {

Var scalar_param(float v) { return Var(Tensor::from_data({1}, {v}), true); }
void set_grad(Var& p, float g) { p.mutable_grad()[0] = g; }

TEST(Adam, FirstStepMovesByLr) {
  Var p = scalar_param(1.0f);
  Adam opt({p}, {.lr = 0.1f});
  set_grad(p, 0.5f);
  opt.step();
  // m = 0.05, v = 2.5e-4, mhat = 0.5, vhat = 0.25: 1 - 0.1 * 0.5 / (0.5 + 1e-8)
  EXPECT_NEAR(p.value()[0], 0.9f, 1e-6);
}

// Hand-unrolled torch.optim.Adam for two steps with grads g1, g2 (doubles).
double adam_two_steps(double p, double g1, double g2, double lr, double wd, bool decoupled) {
  const double b1 = 0.9, b2 = 0.999, eps = 1e-8;
  double m = 0, v = 0;
  const double gs[2] = {g1, g2};
  for (int t = 1; t <= 2; ++t) {
    double g = gs[t - 1];
    if (decoupled)
      p *= 1 - lr * wd;
    else
      g += wd * p;
    m = b1 * m + (1 - b1) * g;
    v = b2 * v + (1 - b2) * g * g;
    const double bc1 = 1 - std::pow(b1, t), bc2 = 1 - std::pow(b2, t);
    p -= lr / bc1 * m / (std::sqrt(v) / std::sqrt(bc2) + eps);
  }
  return p;
}

TEST(Adam, TwoStepsWithWeightDecayMatchHandComputation) {
  for (bool decoupled : {false, true}) {
    Var p = scalar_param(2.0f);
    Adam opt({p}, {.lr = 0.05f, .weight_decay = 0.1f, .decoupled = decoupled});
    set_grad(p, 0.3f);
    opt.step();
    set_grad(p, -1.2f);
    opt.step();
    EXPECT_NEAR(p.value()[0], adam_two_steps(2.0, 0.3, -1.2, 0.05, 0.1, decoupled), 1e-5)
        << decoupled;
    EXPECT_EQ(opt.steps(), 2);
  }
}

TEST(Adam, SkipsParametersWithoutGrad) {
  Var a = scalar_param(1.0f), b = scalar_param(1.0f);
  Adam opt({a, b}, {.lr = 0.1f});
  set_grad(a, 1.0f);
  opt.step();
  EXPECT_NEAR(a.value()[0], 0.9f, 1e-6);
  EXPECT_EQ(b.value()[0], 1.0f);
}

TEST(RMSprop, StepMatchesTorchFormula) {
  // A2C settings: alpha 0.99, eps 1e-5 outside the sqrt, square average from 0.
  Var p = scalar_param(1.0f);
  RMSprop opt({p}, {.lr = 0.01f, .alpha = 0.99f, .eps = 1e-5f});
  set_grad(p, 0.5f);
  opt.step();
  // sq = 0.01 * 0.25 = 0.0025, avg = 0.05 + 1e-5: 1 - 0.01 * 0.5 / 0.05001
  EXPECT_NEAR(p.value()[0], 1.0 - 0.005 / 0.05001, 1e-6);
}

TEST(RMSprop, CenteredWithMomentum) {
  Var p = scalar_param(1.0f);
  RMSprop opt({p}, {.lr = 0.01f, .alpha = 0.9f, .eps = 1e-8f, .momentum = 0.5f, .centered = true});
  double w = 1.0, sq = 0, ga = 0, buf = 0;
  for (double g : {0.5, -0.25}) {
    set_grad(p, static_cast<float>(g));
    opt.step();
    sq = 0.9 * sq + 0.1 * g * g;
    ga = 0.9 * ga + 0.1 * g;
    buf = 0.5 * buf + g / (std::sqrt(sq - ga * ga) + 1e-8);
    w -= 0.01 * buf;
  }
  EXPECT_NEAR(p.value()[0], w, 1e-5);
}

TEST(ClipGradNorm, ScalesToMaxNorm) {
  Var a(Tensor::zeros({2}), true), b(Tensor::zeros({1}), true);
  a.mutable_grad()[0] = 3.0f;
  b.mutable_grad()[0] = 4.0f;
  EXPECT_FLOAT_EQ(clip_grad_norm({a, b}, 1.0f), 5.0f);
  EXPECT_NEAR(a.grad()[0], 3.0f / (5.0f + 1e-6f), 1e-6);
  EXPECT_NEAR(b.grad()[0], 4.0f / (5.0f + 1e-6f), 1e-6);
  // Under the limit: untouched.
  EXPECT_NEAR(clip_grad_norm({a, b}, 10.0f), 1.0f, 1e-5);
  EXPECT_NEAR(b.grad()[0], 4.0f / (5.0f + 1e-6f), 1e-6);
}

TEST(LrSchedule, ConstantLinearCosineOneCycle) {
  EXPECT_EQ(LrSchedule::constant(0.3f).at(1000), 0.3f);
  const LrSchedule lin = LrSchedule::linear(1.0f, 0.0f, 100);
  EXPECT_FLOAT_EQ(lin.at(0), 1.0f);
  EXPECT_FLOAT_EQ(lin.at(25), 0.75f);
  EXPECT_FLOAT_EQ(lin.at(200), 0.0f);
  // torch CosineAnnealingLR(lr=1, T_max=100, eta_min=0.1): 0.55 at step 50, 0.1 from 100 on.
  const LrSchedule cos = LrSchedule::cosine(1.0f, 100, 0.1f);
  EXPECT_FLOAT_EQ(cos.at(0), 1.0f);
  EXPECT_NEAR(cos.at(25), 0.1f + 0.9f * 0.5f * (1.0f + std::sqrt(0.5f)), 1e-6);
  EXPECT_NEAR(cos.at(50), 0.55f, 1e-6);
  EXPECT_NEAR(cos.at(100), 0.1f, 1e-6);
  EXPECT_NEAR(cos.at(150), 0.1f, 1e-6);
  // torch OneCycleLR(max_lr=1, total_steps=100): 0.04 at 0, 1 at step 29, 4e-6 at step 99.
  const LrSchedule oc = LrSchedule::one_cycle(1.0f, 100);
  EXPECT_NEAR(oc.at(0), 0.04f, 1e-7);
  EXPECT_NEAR(oc.at(29), 1.0f, 1e-6);
  EXPECT_NEAR(oc.at(99), 4e-6f, 1e-9);
  EXPECT_GT(oc.at(10), oc.at(5));
  EXPECT_LT(oc.at(60), oc.at(40));
}

}  // namespace
}  // namespace gwrl::nn
