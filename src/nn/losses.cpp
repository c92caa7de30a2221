// Loss functions: fused kernels where inputs are large (squared errors, NLL), compositions
// of differentiable ops elsewhere.
#include "nn/losses.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "nn/ops.h"
#include "nn/simd.h"

namespace gwrl::nn {
namespace {

Var squared_error(const Var& pred, const Var& target, bool average, const char* name) {
  if (pred.shape() != target.shape())
    throw_shape_error(name, pred.shape(), target.shape(), "(pred, target) differ");
  const int64_t n = pred.numel();
  if (n == 0) throw std::invalid_argument(std::string(name) + ": empty input");
  const float* p = pred.value().data();
  const float* t = target.value().data();
  // Float lane sums over blocks of 4096, the blocks added in double (nn/simd.h's order).
  double acc = 0.0;
  for (int64_t b = 0; b < n; b += 4096)
    acc += simd::sum_sq_diff(p + b, t + b, std::min<int64_t>(4096, n - b));
  const float scale = average ? 1.0f / static_cast<float>(n) : 1.0f;
  return make_op_result(Tensor::scalar(static_cast<float>(acc) * scale), {pred, target},
                        [scale, n](Node& self) {
                          const float g2 = 2.0f * scale * self.grad[0];
                          const float* p = self.parent_value(0).data();
                          const float* t = self.parent_value(1).data();
                          if (self.needs_grad(0)) {
                            float* gp = self.parent_grad(0).data();
                            for (int64_t i = 0; i < n; ++i) gp[i] += g2 * (p[i] - t[i]);
                          }
                          if (self.needs_grad(1)) {
                            float* gt = self.parent_grad(1).data();
                            for (int64_t i = 0; i < n; ++i) gt[i] -= g2 * (p[i] - t[i]);
                          }
                        });
}

void require_same(const Var& a, const Var& b, const char* op) {
  if (a.shape() != b.shape()) throw_shape_error(op, a.shape(), b.shape(), "differ");
}

void require_2d(const Var& a, const char* op) {
  if (a.rank() != 2)
    throw std::invalid_argument(std::string(op) + ": expects [N, D], got " + a.shape_string());
}

}  // namespace

Var mse_loss(const Var& pred, const Var& target) {
  return squared_error(pred, target, true, "mse_loss");
}
Var sse_loss(const Var& pred, const Var& target) {
  return squared_error(pred, target, false, "sse_loss");
}

Var gaussian_kl_standard(const Var& mu, const Var& logvar) {
  require_2d(mu, "gaussian_kl_standard");
  require_same(mu, logvar, "gaussian_kl_standard (mu, logvar)");
  // 0.5 * sum(mu^2 + exp(lv) - 1 - lv)
  return sum(square(mu) + exp(logvar) - logvar - 1.0f, 1) * 0.5f;
}

Var gaussian_kl(const Var& mu1, const Var& logvar1, const Var& mu2, const Var& logvar2) {
  require_2d(mu1, "gaussian_kl");
  require_same(mu1, logvar1, "gaussian_kl (mu1, logvar1)");
  require_same(mu1, mu2, "gaussian_kl (mu1, mu2)");
  require_same(mu1, logvar2, "gaussian_kl (mu1, logvar2)");
  // 0.5 * sum(lv2 - lv1 + (exp(lv1) + (mu1 - mu2)^2) / exp(lv2) - 1)
  Var ratio = (exp(logvar1) + square(mu1 - mu2)) * exp(neg(logvar2));
  return sum(logvar2 - logvar1 + ratio - 1.0f, 1) * 0.5f;
}

Var nll_loss(const Var& log_probs, const std::vector<int>& targets) {
  require_2d(log_probs, "nll_loss");
  if (log_probs.dim(0) == 0) throw std::invalid_argument("nll_loss: empty batch");
  return neg(mean(pick(log_probs, targets)));
}

Var cross_entropy(const Var& logits, const std::vector<int>& targets) {
  require_2d(logits, "cross_entropy");
  return nll_loss(log_softmax(logits, 1), targets);
}

Var clip_loss(const Var& za, const Var& zb, float logit_scale) {
  require_2d(za, "clip_loss");
  require_same(za, zb, "clip_loss (za, zb)");
  const int64_t n = za.dim(0);
  std::vector<int> diag(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) diag[i] = static_cast<int>(i);
  Var logits = matmul(l2_normalize(za, 1), transpose(l2_normalize(zb, 1))) * logit_scale;
  return (cross_entropy(logits, diag) + cross_entropy(transpose(logits), diag)) * 0.5f;
}

Var categorical_log_prob(const Var& logits, const std::vector<int>& actions) {
  require_2d(logits, "categorical_log_prob");
  return pick(log_softmax(logits, 1), actions);
}

Var categorical_entropy(const Var& logits) {
  require_2d(logits, "categorical_entropy");
  Var logp = log_softmax(logits, 1);
  return neg(sum(exp(logp) * logp, 1));
}

Var gaussian_log_prob(const Var& mean, const Var& log_std, const Tensor& actions) {
  require_2d(mean, "gaussian_log_prob");
  if (log_std.shape() != Shape{mean.dim(1)})
    throw_shape_error("gaussian_log_prob (mean, log_std)", mean.shape(), log_std.shape(),
                      "are not compatible");
  if (actions.shape() != mean.shape())
    throw_shape_error("gaussian_log_prob (mean, actions)", mean.shape(), actions.shape(), "differ");
  const float half_log_2pi = 0.5f * std::log(2.0f * std::numbers::pi_v<float>);
  Var z = (Var(actions) - mean) * exp(neg(log_std));
  return neg(sum(square(z) * 0.5f + log_std + half_log_2pi, 1));
}

Var gaussian_entropy(const Var& log_std, int64_t n) {
  if (log_std.rank() != 1)
    throw std::invalid_argument("gaussian_entropy: log_std must be [D], got " +
                                log_std.shape_string());
  const float per_dim = 0.5f + 0.5f * std::log(2.0f * std::numbers::pi_v<float>);
  Var total = sum(log_std) + per_dim * static_cast<float>(log_std.dim(0));
  return add(Var(Tensor(Shape{n}, 0.0f)), total);
}

}  // namespace gwrl::nn
