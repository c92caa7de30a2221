// torch.nn.init equivalents (same distributions; the random stream is gwrl::Rng's).
// GCC 12 reports false -Wmaybe-uninitialized inside Eigen's AVX-512 GEMM kernels.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include "nn/init.h"

#include <Eigen/QR>
#include <cmath>
#include <stdexcept>

namespace gwrl::nn {

int64_t fan_in(const Tensor& weight) {
  if (weight.rank() < 2)
    throw std::invalid_argument("fan_in: weight must have rank >= 2, got " + weight.shape_string());
  int64_t receptive = 1;
  for (int i = 2; i < weight.rank(); ++i) receptive *= weight.dim(i);
  return weight.dim(1) * receptive;
}

void kaiming_uniform_default(Tensor& weight, Rng& rng) {
  const float bound = 1.0f / std::sqrt(static_cast<float>(fan_in(weight)));
  for (int64_t i = 0; i < weight.numel(); ++i) weight[i] = rng.uniform(-bound, bound);
}

void bias_uniform_default(Tensor& bias, int64_t fan, Rng& rng) {
  const float bound = fan > 0 ? 1.0f / std::sqrt(static_cast<float>(fan)) : 0.0f;
  for (int64_t i = 0; i < bias.numel(); ++i) bias[i] = rng.uniform(-bound, bound);
}

void orthogonal(Tensor& weight, float gain, Rng& rng) {
  if (weight.rank() < 2)
    throw std::invalid_argument("orthogonal: needs rank >= 2, got " + weight.shape_string());
  const int64_t rows = weight.dim(0), cols = weight.numel() / rows;
  const bool flip = rows < cols;
  const int64_t m = flip ? cols : rows, n = flip ? rows : cols;  // m >= n
  Eigen::MatrixXd a(m, n);
  // Fill in the [rows, cols] order torch draws, then transpose if needed.
  Eigen::MatrixXd drawn(rows, cols);
  for (int64_t i = 0; i < rows; ++i)
    for (int64_t j = 0; j < cols; ++j) drawn(i, j) = rng.normal();
  a = flip ? Eigen::MatrixXd(drawn.transpose()) : drawn;
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
  Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(m, n);
  const Eigen::MatrixXd r = qr.matrixQR();
  for (int64_t j = 0; j < n; ++j)
    if (r(j, j) < 0) q.col(j) *= -1.0;                                    // unique QR: diag(R) > 0
  const Eigen::MatrixXd out = flip ? Eigen::MatrixXd(q.transpose()) : q;  // [rows, cols]
  for (int64_t i = 0; i < rows; ++i)
    for (int64_t j = 0; j < cols; ++j) weight[i * cols + j] = static_cast<float>(gain * out(i, j));
}

}  // namespace gwrl::nn
