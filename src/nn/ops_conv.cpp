// Differentiable conv2d / conv_transpose2d over the im2col kernels in conv_kernels.cpp.
#include "nn/conv_kernels.h"
#include "nn/op_trace.h"
#include "nn/ops.h"

namespace gwrl::nn {

Var conv2d(const Var& x, const Var& w, const Var& b, int stride, int padding) {
  Tensor y =
      conv2d_forward(x.value(), w.value(), b.defined() ? &b.value() : nullptr, stride, padding);
  if (op_trace_active())  // every output pixel: C*kh*kw taps per output channel
    record_op(
        {"conv2d", x.shape(), w.shape(), stride, padding, 0, y.numel() * w.numel() / w.dim(0)});
  return make_op_result(std::move(y), {x, w, b}, [stride, padding](Node& self) {
    Conv2dGrads grads;
    if (self.needs_grad(0)) grads.x = &self.parent_grad(0);
    if (self.needs_grad(1)) grads.w = &self.parent_grad(1);
    if (self.needs_grad(2)) grads.b = &self.parent_grad(2);
    conv2d_backward(self.parent_value(0), self.parent_value(1), self.grad, stride, padding, grads);
  });
}

Var conv_transpose2d(const Var& x, const Var& w, const Var& b, int stride, int padding,
                     int output_padding) {
  Tensor y = conv_transpose2d_forward(x.value(), w.value(), b.defined() ? &b.value() : nullptr,
                                      stride, padding, output_padding);
  if (op_trace_active())  // every input pixel: Co*kh*kw taps per input channel
    record_op({"conv_transpose2d", x.shape(), w.shape(), stride, padding, output_padding,
               x.numel() * w.numel() / w.dim(0)});
  return make_op_result(std::move(y), {x, w, b}, [stride, padding](Node& self) {
    Conv2dGrads grads;
    if (self.needs_grad(0)) grads.x = &self.parent_grad(0);
    if (self.needs_grad(1)) grads.w = &self.parent_grad(1);
    if (self.needs_grad(2)) grads.b = &self.parent_grad(2);
    conv_transpose2d_backward(self.parent_value(0), self.parent_value(1), self.grad, stride,
                              padding, grads);
  });
}

}  // namespace gwrl::nn
