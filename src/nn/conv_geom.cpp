// A convolution's geometry and argument checks, and the per-channel bias helpers, shared
// by the fast kernels and their references (conv_geom.h).
#include "nn/conv_geom.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "nn/conv_kernels.h"
#include "nn/simd.h"
#include "nn/threads.h"

namespace gwrl::nn::conv_detail {

void add_channel_bias(Tensor& y, const Tensor& b) {
  const int64_t n = y.dim(0), c = y.dim(1), P = y.numel() / std::max<int64_t>(1, n * c);
  float* py = y.data();
  parallel_chunks(n * c, std::max<int64_t>(1, 16384 / std::max<int64_t>(1, P)),
                  [&](int64_t qb, int64_t qe) {
                    for (int64_t q = qb; q < qe; ++q) {
                      const float v = b[q % c];
                      for (int64_t i = 0; i < P; ++i) py[q * P + i] += v;
                    }
                  });
}

void accumulate_channel_sum(const Tensor& gy, Tensor& gb) {
  const int64_t n = gy.dim(0), c = gy.dim(1), P = gy.numel() / std::max<int64_t>(1, n * c);
  for (int64_t ch = 0; ch < c; ++ch) {
    double acc = 0.0;
    for (int64_t i = 0; i < n; ++i) acc += simd::sum(gy.data() + (i * c + ch) * P, P);
    gb[ch] += static_cast<float>(acc);
  }
}

void check_conv_args(const char* op, const Tensor& x, const Tensor& w, const Tensor* b,
                     int64_t bias_size, int stride, int padding) {
  if (x.rank() != 4)
    throw std::invalid_argument(std::string(op) + ": input must be [N, C, H, W], got " +
                                x.shape_string());
  if (w.rank() != 4)
    throw std::invalid_argument(std::string(op) + ": weight must be 4-D, got " + w.shape_string());
  if (x.dim(1) != w.dim(0) && std::string(op).find("transpose") != std::string::npos)
    throw_shape_error(op, x.shape(), w.shape(),
                      "(input, weight [C_in, C_out, kh, kw]) differ in C_in");
  if (b && (b->rank() != 1 || b->dim(0) != bias_size))
    throw_shape_error(op, w.shape(), b->shape(), "(weight, bias) are not compatible");
  if (stride < 1 || padding < 0)
    throw std::invalid_argument(std::string(op) + ": stride must be >= 1 and padding >= 0");
}

ConvGeom conv_geom(const Tensor& x, const Tensor& w, int stride, int padding) {
  check_conv_args("conv2d", x, w, nullptr, 0, stride, padding);
  if (x.dim(1) != w.dim(1))
    throw_shape_error("conv2d", x.shape(), w.shape(), "(input, weight [O, C, kh, kw]) differ in C");
  ConvGeom g{x.dim(1), x.dim(2), x.dim(3), w.dim(2), w.dim(3), stride, padding, 0, 0};
  g.ho = conv_output_size(g.h, g.kh, stride, padding);
  g.wo = conv_output_size(g.w, g.kw, stride, padding);
  if (g.ho <= 0 || g.wo <= 0)
    throw_shape_error("conv2d", x.shape(), w.shape(), "give an empty output");
  return g;
}

// The transposed convolution's output is the image of a convolution whose grid is the input.
ConvGeom conv_transpose_geom(const Tensor& x, const Tensor& w, int stride, int padding,
                             int output_padding) {
  check_conv_args("conv_transpose2d", x, w, nullptr, 0, stride, padding);
  if (output_padding < 0 || output_padding >= stride)
    throw std::invalid_argument("conv_transpose2d: output_padding must be in [0, stride)");
  ConvGeom g{w.dim(1), 0, 0, w.dim(2), w.dim(3), stride, padding, x.dim(2), x.dim(3)};
  g.h = conv_transpose_output_size(x.dim(2), g.kh, stride, padding, output_padding);
  g.w = conv_transpose_output_size(x.dim(3), g.kw, stride, padding, output_padding);
  if (g.h <= 0 || g.w <= 0)
    throw_shape_error("conv_transpose2d", x.shape(), w.shape(), "give an empty output");
  return g;
}

}  // namespace gwrl::nn::conv_detail
