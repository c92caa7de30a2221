// Layers and initialisers: PyTorch parameter names, default init bounds (incl. the
// ConvTranspose fan-in quirk), orthogonal init, batch-norm running statistics, training
// mode propagation, tensor basics.
// GCC 12 reports false -Wmaybe-uninitialized inside Eigen's AVX-512 GEMM kernels.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include "nn/layers.h"

#include <gtest/gtest.h>

#include <cmath>

#include "nn/init.h"

namespace gwrl::nn {
namespace {

float max_abs(const Tensor& t) {
  float m = 0.0f;
  for (int64_t i = 0; i < t.numel(); ++i) m = std::max(m, std::fabs(t[i]));
  return m;
}

TEST(Init, DefaultBoundsFollowTorchFanIn) {
  Rng rng(5);
  Linear fc(50, 7, true, rng);
  EXPECT_LE(max_abs(fc.weight.value()), 1.0f / std::sqrt(50.0f));
  EXPECT_GT(max_abs(fc.weight.value()), 0.9f / std::sqrt(50.0f));
  EXPECT_LE(max_abs(fc.bias.value()), 1.0f / std::sqrt(50.0f));
  Conv2d conv(3, 8, 4, 2, 1, false, rng);
  EXPECT_EQ(fan_in(conv.weight.value()), 48);
  EXPECT_FALSE(conv.bias.defined());
  EXPECT_LE(max_abs(conv.weight.value()), 1.0f / std::sqrt(48.0f));
  // ConvTranspose weight [in, out, k, k]: torch's fan_in is out * k * k.
  ConvTranspose2d convt(16, 2, 3, 1, 0, 0, true, rng);
  EXPECT_EQ(convt.weight.shape(), (Shape{16, 2, 3, 3}));
  EXPECT_EQ(fan_in(convt.weight.value()), 18);
  EXPECT_GT(max_abs(convt.weight.value()), 0.9f / std::sqrt(18.0f));
  EXPECT_LE(max_abs(convt.bias.value()), 1.0f / std::sqrt(18.0f));
}

TEST(Init, OrthogonalRowsOrColumnsAreOrthonormal) {
  Rng rng(6);
  for (Shape s : {Shape{4, 9}, Shape{9, 4}, Shape{5, 5}}) {
    Tensor w(s);
    orthogonal(w, 2.0f, rng);
    const RowMatrix m = w.matrix().cast<float>();
    const RowMatrix gram =
        s[0] <= s[1] ? RowMatrix(m * m.transpose()) : RowMatrix(m.transpose() * m);
    const int64_t k = std::min(s[0], s[1]);
    for (int64_t i = 0; i < k; ++i)
      for (int64_t j = 0; j < k; ++j)
        EXPECT_NEAR(gram(i, j), i == j ? 4.0f : 0.0f, 1e-4) << shape_string(s);
  }
}

TEST(Layers, NamesShapesAndTrainingMode) {
  Rng rng(1);
  Mlp mlp({3, 8, 8, 2}, Activation::kTanh, false, rng);
  auto names = mlp.named_parameters();
  ASSERT_EQ(names.size(), 6u);
  EXPECT_EQ(names[0].first, "0.weight");
  EXPECT_EQ(names[5].first, "2.bias");
  EXPECT_EQ(mlp.parameter_count(), 3 * 8 + 8 + 8 * 8 + 8 + 8 * 2 + 2);
  Var y = mlp.forward(Var(Tensor::ones({5, 3})));
  EXPECT_EQ(y.shape(), (Shape{5, 2}));

  BatchNorm bn(3);
  auto buffers = bn.named_buffers();
  ASSERT_EQ(buffers.size(), 2u);
  EXPECT_EQ(buffers[0].first, "running_mean");
  mlp.set_training(false);
  EXPECT_FALSE(mlp.training());
  EXPECT_FALSE(mlp.layers[1].training());
}

TEST(Layers, BatchNormRunningStatsUseUnbiasedVariance) {
  BatchNorm bn(2, 0.1f);
  // channel 0: values 1, 3 (mean 2, unbiased var 2); channel 1: 0, 0
  Var x(Tensor::from_data({2, 2}, {1.0f, 0.0f, 3.0f, 0.0f}));
  Var y = bn.forward(x);
  EXPECT_NEAR(bn.running_mean[0], 0.2f, 1e-6);
  EXPECT_NEAR(bn.running_var[0], 0.9f + 0.1f * 2.0f, 1e-6);
  EXPECT_NEAR(bn.running_var[1], 0.9f, 1e-6);
  // normalised with the biased variance 1: (1 - 2) / sqrt(1 + eps)
  EXPECT_NEAR(y.value()[0], -1.0f / std::sqrt(1.0f + 1e-5f), 1e-5);
  bn.set_training(false);
  Var e = bn.forward(x);
  EXPECT_NEAR(e.value()[0], (1.0f - 0.2f) / std::sqrt(1.1f + 1e-5f), 1e-5);
  EXPECT_NEAR(bn.running_mean[0], 0.2f, 1e-6);  // eval does not update
}

TEST(Tensor, ShapesReshapeAndErrors) {
  Tensor t = Tensor::from_data({2, 3}, {1, 2, 3, 4, 5, 6});
  EXPECT_EQ(t.dim(-1), 3);
  EXPECT_EQ(t.reshaped({3, -1}).shape(), (Shape{3, 2}));
  EXPECT_THROW(t.reshaped({4, -1}), std::invalid_argument);
  EXPECT_THROW(Tensor::from_data({2, 2}, {1, 2, 3}), std::invalid_argument);
  EXPECT_EQ(Tensor().numel(), 0);
  EXPECT_EQ(Tensor::scalar(2.0f).numel(), 1);
  EXPECT_EQ(Tensor::scalar(2.0f).rank(), 0);
  EXPECT_EQ(t.matrix()(1, 2), 6.0f);
  Tensor copy = t;
  copy[0] = 100.0f;
  EXPECT_EQ(t[0], 1.0f);  // deep copy
  EXPECT_EQ(shape_string({2, 3}), "[2, 3]");
}

}  // namespace
}  // namespace gwrl::nn
