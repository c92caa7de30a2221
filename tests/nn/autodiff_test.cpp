// Tape behaviour: no-grad mode records nothing, gradients accumulate across uses and
// backward calls, intermediate grads are freed, errors are clear.
#include <gtest/gtest.h>

#include "nn/ops.h"

namespace gwrl::nn {
namespace {

TEST(Autodiff, NoGradGuardRecordsNothing) {
  Var w(Tensor::full({2, 2}, 0.5f), true);
  Var x(Tensor::ones({3, 2}));
  {
    NoGradGuard guard;
    EXPECT_FALSE(grad_enabled());
    Var y = tanh(linear(x, w));
    EXPECT_FALSE(y.requires_grad());
    EXPECT_TRUE(y.node()->parents.empty());
    EXPECT_TRUE(y.node()->is_leaf());
    { NoGradGuard nested; }
    EXPECT_FALSE(grad_enabled());
  }
  EXPECT_TRUE(grad_enabled());
  Var y = tanh(linear(x, w));
  EXPECT_TRUE(y.requires_grad());
  EXPECT_EQ(y.node()->parents.size(), 1u);
}

TEST(Autodiff, OpsWithoutGradInputsRecordNothing) {
  Var a(Tensor::ones({2})), b(Tensor::ones({2}));
  Var c = a * b + 1.0f;
  EXPECT_FALSE(c.requires_grad());
  EXPECT_TRUE(c.node()->parents.empty());
}

TEST(Autodiff, GradientsAccumulateAcrossPathsAndCalls) {
  Var x(Tensor::from_data({1}, {3.0f}), true);
  Var y = x * x + x * 2.0f;  // dy/dx = 2x + 2 = 8
  y.backward();
  EXPECT_FLOAT_EQ(x.grad()[0], 8.0f);
  Var z = x * x + x * 2.0f;
  z.backward();
  EXPECT_FLOAT_EQ(x.grad()[0], 16.0f);
  x.zero_grad();
  EXPECT_FLOAT_EQ(x.grad()[0], 0.0f);
}

TEST(Autodiff, DiamondGraphVisitsSharedNodeOnce) {
  // h = exp(x) is used by two branches; its backward must run once with the full sum.
  Var x(Tensor::from_data({1}, {0.5f}), true);
  Var h = exp(x);
  Var y = h * 3.0f + square(h);
  y.backward();
  const float e = std::exp(0.5f);
  EXPECT_NEAR(x.grad()[0], 3.0f * e + 2.0f * e * e, 1e-5);
}

TEST(Autodiff, IntermediateGradsAreFreedAndDetachCuts) {
  Var x(Tensor::ones({2}), true);
  Var h = x * 2.0f;
  Var y = sum(h * h);
  y.backward();
  EXPECT_FALSE(h.has_grad());
  EXPECT_TRUE(x.has_grad());
  Var d = h.detach();
  EXPECT_FALSE(d.requires_grad());
  EXPECT_THROW(sum(d).backward(), std::logic_error);
}

TEST(Autodiff, BackwardNeedsScalarOrSeed) {
  Var x(Tensor::ones({2}), true);
  Var y = x * 3.0f;
  EXPECT_THROW(y.backward(), std::invalid_argument);
  y.backward(Tensor::from_data({2}, {1.0f, 2.0f}));
  EXPECT_FLOAT_EQ(x.grad()[0], 3.0f);
  EXPECT_FLOAT_EQ(x.grad()[1], 6.0f);
}

TEST(Autodiff, BroadcastErrorNamesOpAndShapes) {
  Var a(Tensor({2, 3})), b(Tensor({4}));
  try {
    add(a, b);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "add: shapes [2, 3] and [4] cannot be broadcast together");
  }
}

}  // namespace
}  // namespace gwrl::nn
