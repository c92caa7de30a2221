// Convolution kernels on plain Tensors: a patch matrix (im2row for the forward and the
// weight gradient, im2col / col2im elsewhere) plus one large GEMM per batch chunk (batch
// folded into the GEMM's N dimension), or, for few channels on wide grids, the direct
// kernels of conv_direct.h; the transposed convolution is the adjoint of the convolution
// (its forward is conv2d's input gradient). Each fast kernel has a direct-loop reference
// next to it for tests. Results do not depend on the thread count.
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

// Which kernels the convolutions use: kAuto picks per layer (the direct kernels of
// conv_direct.h where channels are few and the grid wide, the patch matrix + GEMM
// elsewhere); kGemm and kDirect force one (kDirect where it supports the kernel size).
// Tests cover every path.
enum class ConvPath { kAuto, kGemm, kDirect };
void set_conv_path(ConvPath path);
ConvPath conv_path();

// Output size of a convolution / transposed convolution along one dimension.
int64_t conv_output_size(int64_t in, int64_t k, int stride, int padding);
int64_t conv_transpose_output_size(int64_t in, int64_t k, int stride, int padding,
                                   int output_padding);

}  // namespace gwrl::nn
