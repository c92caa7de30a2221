// Internal to the convolution kernels (conv_kernels.cpp, conv_reference.cpp): the shape
// of a convolution, its argument checks, and the bias helpers both implementations share.
#pragma once

#include <cstdint>

#include "nn/tensor.h"

namespace gwrl::nn::conv_detail {

// Geometry of a convolution from an "image" [c, h, w] to a "grid" [ho, wo]; a transposed
// convolution uses the same geometry with image and grid swapped in role.
struct ConvGeom {
  int64_t c, h, w, kh, kw, s, p, ho, wo;
  int64_t ck() const { return c * kh * kw; }
  int64_t grid() const { return ho * wo; }
  int64_t image() const { return c * h * w; }
};

// Checks x [N, C, H, W] against w [O, C, kh, kw] and returns the geometry.
ConvGeom conv_geom(const Tensor& x, const Tensor& w, int stride, int padding);
// x [N, Ci, H, W], w [Ci, Co, kh, kw]: the geometry of the convolution it is the adjoint of.
ConvGeom conv_transpose_geom(const Tensor& x, const Tensor& w, int stride, int padding,
                             int output_padding);
// Throws std::invalid_argument naming `op` unless x and w are 4-D, b (if any) has
// bias_size entries, stride >= 1 and padding >= 0.
void check_conv_args(const char* op, const Tensor& x, const Tensor& w, const Tensor* b,
                     int64_t bias_size, int stride, int padding);

// y [N, C, ...] += b [C] per channel.
void add_channel_bias(Tensor& y, const Tensor& b);
// gb [C] += the sum of gy [N, C, ...] over everything but the channel.
void accumulate_channel_sum(const Tensor& gy, Tensor& gb);

}  // namespace gwrl::nn::conv_detail
