// Convolution kernels on plain Tensors: the fast path is a patch matrix (im2row for the
// forward and the weight gradient, im2col / col2im elsewhere) plus one large Eigen GEMM per
// batch chunk (batch folded into the GEMM's N dimension); the transposed
// convolution is the adjoint of the convolution (its forward is conv2d's input gradient).
// Each fast kernel has a direct-loop reference next to it for tests.
#pragma once

#include "nn/tensor.h"

namespace gwrl::nn {

struct Conv2dGrads {
  Tensor* x = nullptr;  // accumulated into when not null
  Tensor* w = nullptr;
  Tensor* b = nullptr;
};

// x [N, C, H, W], w [O, C, kh, kw], b [O] or nullptr -> [N, O, Ho, Wo]
Tensor conv2d_forward(const Tensor& x, const Tensor& w, const Tensor* b, int stride, int padding);
// Accumulates the gradients of conv2d_forward given gy [N, O, Ho, Wo].
void conv2d_backward(const Tensor& x, const Tensor& w, const Tensor& gy, int stride, int padding,
                     Conv2dGrads grads);

// x [N, Ci, H, W], w [Ci, Co, kh, kw], b [Co] or nullptr -> [N, Co, Ho, Wo]
Tensor conv_transpose2d_forward(const Tensor& x, const Tensor& w, const Tensor* b, int stride,
                                int padding, int output_padding);
void conv_transpose2d_backward(const Tensor& x, const Tensor& w, const Tensor& gy, int stride,
                               int padding, Conv2dGrads grads);

// Direct loops, for tests.
Tensor conv2d_reference(const Tensor& x, const Tensor& w, const Tensor* b, int stride, int padding);
void conv2d_backward_reference(const Tensor& x, const Tensor& w, const Tensor& gy, int stride,
                               int padding, Conv2dGrads grads);
Tensor conv_transpose2d_reference(const Tensor& x, const Tensor& w, const Tensor* b, int stride,
                                  int padding, int output_padding);
void conv_transpose2d_backward_reference(const Tensor& x, const Tensor& w, const Tensor& gy,
                                         int stride, int padding, Conv2dGrads grads);

// Column-buffer budget per batch chunk, in floats (the batch is split into chunks whose
// im2col matrix fits); tests shrink it to exercise chunking.
void set_conv_workspace_limit(int64_t floats);
int64_t conv_workspace_limit();

// conv2d with at most this many output channels uses direct loops instead of a patch
// matrix + GEMM (default 8; 0 forces GEMM everywhere; the forward only at stride 1).
// Tests cover both paths.
void set_conv_direct_threshold(int64_t max_out_channels);
int64_t conv_direct_threshold();

// Output size of a convolution / transposed convolution along one dimension.
int64_t conv_output_size(int64_t in, int64_t k, int stride, int padding);
int64_t conv_transpose_output_size(int64_t in, int64_t k, int stride, int padding, int output_padding);

}  // namespace gwrl::nn
