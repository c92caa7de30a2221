// Checks src/nn against PyTorch 1.13 golden values (tests/golden/nn/golden.txt, written by
// tests/golden/nn/make_golden.py): forward values and input/weight gradients of conv2d,
// conv_transpose2d, batch norm, linear and the CLIP loss, and optimiser trajectories.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "nn/autodiff.h"
#include "nn/losses.h"
#include "nn/ops.h"
#include "nn/optim.h"
#include "nn/tensor.h"

namespace gwrl::nn {
namespace {

// Every tensor of golden.txt by name ("<case>.<tensor>").
const std::map<std::string, Tensor>& golden() {
  static const std::map<std::string, Tensor> tensors = [] {
    const std::string path = std::string(GWRL_SOURCE_DIR) + "/tests/golden/nn/golden.txt";
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open " + path);
    std::map<std::string, Tensor> out;
    std::string header, values;
    while (std::getline(in, header)) {
      if (header.empty() || header[0] == '#') continue;
      if (!std::getline(in, values)) throw std::runtime_error("truncated golden file");
      std::istringstream hs(header), vs(values);
      std::string name;
      int rank = 0;
      hs >> name >> rank;
      Shape shape(static_cast<size_t>(rank));
      for (auto& d : shape) hs >> d;
      std::vector<float> data;
      for (float v; vs >> v;) data.push_back(v);
      if (static_cast<int64_t>(data.size()) != shape_numel(shape))
        throw std::runtime_error("golden tensor " + name + ": wrong number of values");
      out.emplace(name, Tensor::from_data(shape, data));
    }
    return out;
  }();
  return tensors;
}

const Tensor& g(const std::string& name) {
  auto it = golden().find(name);
  if (it == golden().end()) throw std::runtime_error("no golden tensor " + name);
  return it->second;
}

Var leaf(const std::string& name) { return Var(g(name), true); }

// |actual - expected| <= rtol * (|expected| + rms(expected)) elementwise: relative, with
// the tensor's own scale as the floor for elements that are near zero by cancellation.
void expect_close(const Tensor& actual, const Tensor& expected, const std::string& what,
                  float rtol = 1e-4f) {
  ASSERT_EQ(actual.shape(), expected.shape())
      << what << ": shape " << actual.shape_string() << " vs " << expected.shape_string();
  double sq = 0.0;
  for (int64_t i = 0; i < expected.numel(); ++i) sq += double(expected[i]) * expected[i];
  const double rms = expected.numel() ? std::sqrt(sq / double(expected.numel())) : 0.0;
  int bad = 0;
  for (int64_t i = 0; i < expected.numel(); ++i) {
    const double tol = rtol * (std::fabs(expected[i]) + rms) + 1e-7;
    if (std::fabs(double(actual[i]) - expected[i]) > tol && bad++ < 5)
      ADD_FAILURE() << what << "[" << i << "]: " << actual[i] << " vs torch " << expected[i];
  }
  EXPECT_EQ(bad, 0) << what << ": " << bad << " of " << expected.numel() << " elements differ";
}

void expect_close(const Var& actual, const std::string& golden_name) {
  ASSERT_TRUE(actual.defined()) << golden_name;
  expect_close(actual.value(), g(golden_name), golden_name);
}

void expect_grad(const Var& v, const std::string& golden_name) {
  ASSERT_TRUE(v.has_grad()) << golden_name << ": no gradient reached the input";
  expect_close(v.grad(), g(golden_name), golden_name);
}

// ---- conv2d --------------------------------------------------------------------------
void check_conv2d(const std::string& c, bool bias, int stride, int padding) {
  Var x = leaf(c + ".x"), w = leaf(c + ".w"), b = bias ? leaf(c + ".b") : Var();
  Var y = conv2d(x, w, b, stride, padding);
  expect_close(y, c + ".y");
  y.backward(g(c + ".gy"));
  expect_grad(x, c + ".gx");
  expect_grad(w, c + ".gw");
  if (bias) expect_grad(b, c + ".gb");
}

TEST(GoldenConv2d, K4Stride2Pad1NoBias) { check_conv2d("conv2d_k4s2p1_nobias", false, 2, 1); }
TEST(GoldenConv2d, K3Stride1Pad1Bias) { check_conv2d("conv2d_k3s1p1_bias", true, 1, 1); }
TEST(GoldenConv2d, K4Stride1Pad1Bias) { check_conv2d("conv2d_k4s1p1_bias", true, 1, 1); }

// ---- conv_transpose2d ------------------------------------------------------------------
void check_convt(const std::string& c, bool bias, int stride, int padding, int out_pad) {
  Var x = leaf(c + ".x"), w = leaf(c + ".w"), b = bias ? leaf(c + ".b") : Var();
  Var y = conv_transpose2d(x, w, b, stride, padding, out_pad);
  expect_close(y, c + ".y");
  y.backward(g(c + ".gy"));
  expect_grad(x, c + ".gx");
  expect_grad(w, c + ".gw");
  if (bias) expect_grad(b, c + ".gb");
}

TEST(GoldenConvTranspose2d, K8Stride1From1x1) { check_convt("convt_k8s1_from1x1", true, 1, 0, 0); }
TEST(GoldenConvTranspose2d, K4Stride2Pad1NoBias) {
  check_convt("convt_k4s2p1_nobias", false, 2, 1, 0);
}
TEST(GoldenConvTranspose2d, K3Stride2Pad1OutputPadding1) {
  check_convt("convt_k3s2p1op1_bias", true, 2, 1, 1);
}

// ---- linear ------------------------------------------------------------------------------
TEST(GoldenLinear, ForwardAndGradients) {
  Var x = leaf("linear.x"), w = leaf("linear.w"), b = leaf("linear.b");
  Var y = linear(x, w, b);
  expect_close(y, "linear.y");
  y.backward(g("linear.gy"));
  expect_grad(x, "linear.gx");
  expect_grad(w, "linear.gw");
  expect_grad(b, "linear.gb");
}

// ---- batch norm ----------------------------------------------------------------------
void check_batch_norm(const std::string& c, bool training) {
  Var x = leaf(c + ".x"), gamma = leaf(c + ".gamma"), beta = leaf(c + ".beta");
  Tensor running_mean = g(c + ".running_mean_in"), running_var = g(c + ".running_var_in");
  Var y = batch_norm(x, gamma, beta, running_mean, running_var, training, 0.1f, 1e-5f);
  expect_close(y, c + ".y");
  expect_close(running_mean, g(c + ".running_mean_out"), c + ".running_mean_out");
  expect_close(running_var, g(c + ".running_var_out"), c + ".running_var_out");
  y.backward(g(c + ".gy"));
  expect_grad(x, c + ".gx");
  expect_grad(gamma, c + ".ggamma");
  expect_grad(beta, c + ".gbeta");
}

TEST(GoldenBatchNorm, OneDimTrain) { check_batch_norm("bn1d_train", true); }
TEST(GoldenBatchNorm, OneDimEval) { check_batch_norm("bn1d_eval", false); }
TEST(GoldenBatchNorm, TwoDimTrain) { check_batch_norm("bn2d_train", true); }
TEST(GoldenBatchNorm, TwoDimEval) { check_batch_norm("bn2d_eval", false); }

// ---- CLIP loss -----------------------------------------------------------------------
TEST(GoldenLosses, ClipSymmetricCrossEntropy) {
  Var za = leaf("clip.za"), zb = leaf("clip.zb");
  Var loss = clip_loss(za, zb, g("clip.scale").item());
  expect_close(loss, "clip.loss");
  loss.backward();
  expect_grad(za, "clip.gza");
  expect_grad(zb, "clip.gzb");
}

// ---- optimisers: y = W2 tanh(W1 x + b1) + b2, L = mean((y - t)^2), five steps ----------
template <class MakeOptimizer>
void check_trajectory(const std::string& c, MakeOptimizer make_optimizer) {
  const Var x(g(c + ".x")), t(g(c + ".t"));
  const std::vector<std::string> names = {"w1", "b1", "w2", "b2"};
  std::vector<Var> params;
  for (const auto& n : names) params.push_back(leaf(c + "." + n + ".init"));
  auto optimizer = make_optimizer(params);
  for (int step = 0; step < 5; ++step) {
    const std::string s = c + ".step" + std::to_string(step) + ".";
    optimizer.zero_grad();
    Var y = linear(tanh(linear(x, params[0], params[1])), params[2], params[3]);
    Var loss = mean(square(y - t));
    expect_close(loss, s + "loss");
    loss.backward();
    for (size_t i = 0; i < names.size(); ++i) expect_grad(params[i], s + names[i] + ".grad");
    optimizer.step();
    for (size_t i = 0; i < names.size(); ++i) expect_close(params[i], s + names[i] + ".after");
  }
}

TEST(GoldenOptim, AdamFiveSteps) {
  check_trajectory("adam", [](const std::vector<Var>& p) {
    AdamOptions o;
    o.lr = 0.05f;
    o.beta1 = 0.9f;
    o.beta2 = 0.999f;
    o.eps = 1e-5f;
    return Adam(p, o);
  });
}

TEST(GoldenOptim, AdamCoupledWeightDecayFiveSteps) {
  check_trajectory("adam_l2", [](const std::vector<Var>& p) {
    AdamOptions o;
    o.lr = 0.05f;
    o.eps = 1e-8f;
    o.weight_decay = 0.1f;
    o.decoupled = false;
    return Adam(p, o);
  });
}

TEST(GoldenOptim, AdamWFiveSteps) {
  check_trajectory("adamw", [](const std::vector<Var>& p) {
    AdamOptions o;
    o.lr = 0.05f;
    o.eps = 1e-8f;
    o.weight_decay = 0.1f;
    o.decoupled = true;
    return Adam(p, o);
  });
}

TEST(GoldenOptim, RmspropAsSb3A2cFiveSteps) {
  check_trajectory("rmsprop", [](const std::vector<Var>& p) {
    RmspropOptions o;
    o.lr = 0.01f;
    o.alpha = 0.99f;
    o.eps = 1e-5f;
    return RMSprop(p, o);
  });
}

TEST(GoldenOptim, ClipGradNormGlobal) {
  Var p1(Tensor::zeros({3, 4}), true), p2(Tensor::zeros({5}), true);
  p1.mutable_grad() = g("clipnorm.g1");
  p2.mutable_grad() = g("clipnorm.g2");
  const float total = clip_grad_norm({p1, p2}, 0.5f);
  EXPECT_NEAR(total, g("clipnorm.total_norm").item(), 1e-4f * g("clipnorm.total_norm").item());
  expect_close(p1.grad(), g("clipnorm.g1_after"), "clipnorm.g1_after");
  expect_close(p2.grad(), g("clipnorm.g2_after"), "clipnorm.g2_after");
}

}  // namespace
}  // namespace gwrl::nn
