// Differentiable tensor ops on Vars (PyTorch semantics and layouts: NCHW, Linear weight
// [out, in], ConvTranspose weight [C_in, C_out, kh, kw], numpy broadcasting). Each op computes
// its value eagerly and records a backward closure when an input requires grad.
#pragma once

#include <vector>

#include "nn/autodiff.h"
#include "nn/tensor.h"

namespace gwrl::nn {

// ---- linear algebra (ops_linear.cpp)
// a [M, K] x b [K, N] -> [M, N]
Var matmul(const Var& a, const Var& b);
// x [N, in], w [out, in], b [out] or empty -> [N, out] = x w^T + b
Var linear(const Var& x, const Var& w, const Var& b = Var());
// 2-D transpose: [M, N] -> [N, M]
Var transpose(const Var& x);

// ---- broadcasting elementwise binary ops (ops_elementwise.cpp)
Var add(const Var& a, const Var& b);
Var sub(const Var& a, const Var& b);
Var mul(const Var& a, const Var& b);
Var div(const Var& a, const Var& b);
// Elementwise min / max; on ties the gradient is split evenly (as torch.minimum/maximum).
Var minimum(const Var& a, const Var& b);
Var maximum(const Var& a, const Var& b);
// The shape numpy broadcasting gives; throws std::invalid_argument naming `op`.
Shape broadcast_shape(const Shape& a, const Shape& b, const char* op);

// ---- scalar and unary ops
Var add_scalar(const Var& x, float s);
Var mul_scalar(const Var& x, float s);
Var rsub_scalar(float s, const Var& x);  // s - x
Var rdiv_scalar(float s, const Var& x);  // s / x
Var pow_scalar(const Var& x, float p);   // x^p
Var neg(const Var& x);
Var exp(const Var& x);
Var log(const Var& x);
Var relu(const Var& x);
Var tanh(const Var& x);
Var sigmoid(const Var& x);
Var square(const Var& x);
Var sqrt(const Var& x);
Var abs(const Var& x);
// Gradient passes where lo <= x <= hi (as torch.clamp).
Var clamp(const Var& x, float lo, float hi);

Var operator+(const Var& a, const Var& b);
Var operator-(const Var& a, const Var& b);
Var operator*(const Var& a, const Var& b);
Var operator/(const Var& a, const Var& b);
Var operator+(const Var& a, float s);
Var operator-(const Var& a, float s);
Var operator*(const Var& a, float s);
Var operator/(const Var& a, float s);
Var operator+(float s, const Var& a);
Var operator-(float s, const Var& a);
Var operator*(float s, const Var& a);
Var operator/(float s, const Var& a);
Var operator-(const Var& a);

// ---- reductions and normalisations (ops_reduce.cpp)
// Sum / mean of all elements -> shape {} (one element).
Var sum(const Var& x);
Var mean(const Var& x);
Var sum(const Var& x, int axis, bool keepdim = false);
Var mean(const Var& x, int axis, bool keepdim = false);
Var softmax(const Var& x, int axis);
Var log_softmax(const Var& x, int axis);
// x / max(||x||_2 along axis, eps), as torch.nn.functional.normalize.
Var l2_normalize(const Var& x, int axis, float eps = 1e-12f);

// ---- shape ops (ops_shape.cpp)
Var concat(const std::vector<Var>& xs, int axis);
// Elements [begin, end) along axis.
Var slice(const Var& x, int axis, int64_t begin, int64_t end);
Var reshape(const Var& x, Shape shape);
// [N, ...] -> [N, prod(...)]
Var flatten(const Var& x);
// Zero padding of the last two dims of [N, C, H, W].
Var pad2d(const Var& x, int left, int right, int top, int bottom);
// x [N, K], indices (N values in [0, K)) -> [N] with x[i, indices[i]].
Var pick(const Var& x, const std::vector<int>& indices);

// ---- convolutions (ops_conv.cpp)
// x [N, C, H, W], w [O, C, kh, kw], b [O] or empty -> [N, O, Ho, Wo]
Var conv2d(const Var& x, const Var& w, const Var& b, int stride = 1, int padding = 0);
// x [N, C_in, H, W], w [C_in, C_out, kh, kw], b [C_out] or empty -> [N, C_out, Ho, Wo],
// Ho = (H - 1) * stride - 2 * padding + kh + output_padding
Var conv_transpose2d(const Var& x, const Var& w, const Var& b, int stride = 1, int padding = 0,
                     int output_padding = 0);

// ---- batch normalisation (ops_norm.cpp)
// x [N, C] or [N, C, H, W], gamma/beta [C] (or empty for no affine). Training: batch
// statistics (biased variance normalises, unbiased variance enters the running average with
// `momentum`); eval: running statistics. As torch.nn.functional.batch_norm.
Var batch_norm(const Var& x, const Var& gamma, const Var& beta, Tensor& running_mean,
               Tensor& running_var, bool training, float momentum = 0.1f, float eps = 1e-5f);

}  // namespace gwrl::nn
