// Matrix product, affine layer (PyTorch weight layout [out, in]) and 2-D transpose, all on
// nn::gemm (Eigen's GEMM on a fixed partition, so thread-count independent).
// GCC 12 reports false -Wmaybe-uninitialized inside Eigen's AVX-512 GEMM kernels.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include <stdexcept>

#include "nn/gemm.h"
#include "nn/op_trace.h"
#include "nn/ops.h"

namespace gwrl::nn {
namespace {
void require_2d(const Var& v, const char* op, const char* what) {
  if (v.rank() != 2)
    throw std::invalid_argument(std::string(op) + ": " + what + " must be 2-D, got " +
                                v.shape_string());
}
}  // namespace

Var matmul(const Var& a, const Var& b) {
  require_2d(a, "matmul", "a");
  require_2d(b, "matmul", "b");
  if (a.dim(1) != b.dim(0)) throw_shape_error("matmul", a.shape(), b.shape(), "are not compatible");
  Tensor y = Tensor::uninitialized(Shape{a.dim(0), b.dim(1)});
  gemm(y.matrix(), a.value().matrix(), b.value().matrix());
  if (op_trace_active())
    record_op({"matmul", a.shape(), b.shape(), 1, 0, 0, a.dim(0) * a.dim(1) * b.dim(1)});
  return make_op_result(std::move(y), {a, b}, [](Node& self) {
    const auto g = self.grad.matrix();
    if (self.needs_grad(0))
      gemm(self.parent_grad(0).matrix(), g, self.parent_value(1).matrix().transpose(), true);
    if (self.needs_grad(1))
      gemm(self.parent_grad(1).matrix(), self.parent_value(0).matrix().transpose(), g, true);
  });
}

Var linear(const Var& x, const Var& w, const Var& b) {
  require_2d(x, "linear", "x");
  require_2d(w, "linear", "weight");
  if (x.dim(1) != w.dim(1))
    throw_shape_error("linear", x.shape(), w.shape(),
                      "(input, weight [out, in]) are not compatible");
  const int64_t out = w.dim(0);
  if (b.defined() && (b.rank() != 1 || b.dim(0) != out))
    throw_shape_error("linear", w.shape(), b.shape(), "(weight, bias) are not compatible");
  Tensor y = Tensor::uninitialized(Shape{x.dim(0), out});
  auto ym = y.matrix();
  gemm(ym, x.value().matrix(), w.value().matrix().transpose());
  if (op_trace_active()) record_op({"linear", x.shape(), w.shape(), 1, 0, 0, x.dim(0) * w.numel()});
  if (b.defined()) ym.rowwise() += Eigen::Map<const Eigen::RowVectorXf>(b.value().data(), out);
  return make_op_result(std::move(y), {x, w, b}, [](Node& self) {
    const auto g = self.grad.matrix();
    if (self.needs_grad(0))
      gemm(self.parent_grad(0).matrix(), g, self.parent_value(1).matrix(), true);
    if (self.needs_grad(1))
      gemm(self.parent_grad(1).matrix(), g.transpose(), self.parent_value(0).matrix(), true);
    if (self.needs_grad(2)) {
      Tensor& gb = self.parent_grad(2);
      Eigen::Map<Eigen::RowVectorXf>(gb.data(), gb.numel()) += g.colwise().sum();
    }
  });
}

Var transpose(const Var& x) {
  require_2d(x, "transpose", "x");
  Tensor y = Tensor::uninitialized(Shape{x.dim(1), x.dim(0)});
  y.matrix() = x.value().matrix().transpose();
  return make_op_result(std::move(y), {x}, [](Node& self) {
    self.parent_grad(0).matrix() += self.grad.matrix().transpose();
  });
}

}  // namespace gwrl::nn
