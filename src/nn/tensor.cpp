// Tensor storage, construction and shape helpers.
#include "nn/tensor.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace gwrl::nn {

std::string shape_string(const Shape& shape) {
  std::ostringstream out;
  out << '[';
  for (size_t i = 0; i < shape.size(); ++i) out << (i ? ", " : "") << shape[i];
  out << ']';
  return out.str();
}

int64_t shape_numel(const Shape& shape) {
  int64_t n = 1;
  for (int64_t d : shape) {
    if (d < 0)
      throw std::invalid_argument("tensor: negative dimension in shape " + shape_string(shape));
    n *= d;
  }
  return n;
}

void throw_shape_error(const std::string& op, const Shape& a, const Shape& b,
                       const std::string& what) {
  throw std::invalid_argument(op + ": shapes " + shape_string(a) + " and " + shape_string(b) + " " +
                              what);
}

int normalize_axis(int axis, int rank, const char* op) {
  const int a = axis < 0 ? axis + rank : axis;
  if (a < 0 || a >= rank) {
    throw std::invalid_argument(std::string(op) + ": axis " + std::to_string(axis) +
                                " out of range for rank " + std::to_string(rank));
  }
  return a;
}

Shape resolve_shape(Shape shape, int64_t numel, const char* op) {
  int infer = -1;
  int64_t known = 1;
  for (size_t i = 0; i < shape.size(); ++i) {
    if (shape[i] == -1) {
      if (infer >= 0)
        throw std::invalid_argument(std::string(op) + ": more than one -1 in " +
                                    shape_string(shape));
      infer = static_cast<int>(i);
    } else if (shape[i] < 0) {
      throw std::invalid_argument(std::string(op) + ": negative dimension in " +
                                  shape_string(shape));
    } else {
      known *= shape[i];
    }
  }
  if (infer >= 0) {
    if (known == 0 || numel % known != 0) {
      throw std::invalid_argument(std::string(op) + ": cannot infer -1 in " + shape_string(shape) +
                                  " for " + std::to_string(numel) + " elements");
    }
    shape[static_cast<size_t>(infer)] = numel / known;
  } else if (known != numel) {
    throw std::invalid_argument(std::string(op) + ": shape " + shape_string(shape) + " has " +
                                std::to_string(known) + " elements, tensor has " +
                                std::to_string(numel));
  }
  return shape;
}

Tensor::Tensor() : shape_{0} {}

Tensor::Tensor(Shape shape, float fill)
    : shape_(std::move(shape)), data_(static_cast<size_t>(shape_numel(shape_)), fill) {}

Tensor Tensor::uninitialized(Shape shape) {
  Tensor t;
  t.data_ = Storage(static_cast<size_t>(shape_numel(shape)));
  t.shape_ = std::move(shape);
  return t;
}

Tensor Tensor::from_data(Shape shape, const std::vector<float>& data) {
  return from_storage(std::move(shape), Storage(data.begin(), data.end()));
}

Tensor Tensor::from_storage(Shape shape, Storage data) {
  const int64_t n = shape_numel(shape);
  if (n != static_cast<int64_t>(data.size())) {
    throw std::invalid_argument("Tensor::from_data: shape " + nn::shape_string(shape) + " needs " +
                                std::to_string(n) + " values, got " + std::to_string(data.size()));
  }
  Tensor t;
  t.shape_ = std::move(shape);
  t.data_ = std::move(data);
  return t;
}

Tensor Tensor::randn(Shape shape, Rng& rng) {
  Tensor t(std::move(shape));
  for (float& v : t.data_) v = rng.normal();
  return t;
}

Tensor Tensor::uniform(Shape shape, float lo, float hi, Rng& rng) {
  Tensor t(std::move(shape));
  for (float& v : t.data_) v = rng.uniform(lo, hi);
  return t;
}

int64_t Tensor::dim(int i) const {
  return shape_[static_cast<size_t>(normalize_axis(i, rank(), "Tensor::dim"))];
}

float Tensor::item() const {
  if (numel() != 1)
    throw std::invalid_argument("Tensor::item: tensor of shape " + shape_string() +
                                " is not one element");
  return data_[0];
}

Tensor Tensor::reshaped(Shape shape) const& {
  Tensor t = *this;
  t.reshape_inplace(std::move(shape));
  return t;
}

Tensor Tensor::reshaped(Shape shape) && {
  reshape_inplace(std::move(shape));
  return std::move(*this);
}

void Tensor::reshape_inplace(Shape shape) {
  shape_ = resolve_shape(std::move(shape), numel(), "reshape");
}

MatrixMap Tensor::matrix(int64_t rows, int64_t cols) {
  if (rows * cols != numel())
    throw_shape_error("Tensor::matrix", shape_, {rows, cols}, "differ in size");
  return MatrixMap(data(), rows, cols);
}

ConstMatrixMap Tensor::matrix(int64_t rows, int64_t cols) const {
  if (rows * cols != numel())
    throw_shape_error("Tensor::matrix", shape_, {rows, cols}, "differ in size");
  return ConstMatrixMap(data(), rows, cols);
}

MatrixMap Tensor::matrix() {
  if (rank() != 2)
    throw std::invalid_argument("Tensor::matrix: tensor " + shape_string() + " is not 2-D");
  return matrix(shape_[0], shape_[1]);
}

ConstMatrixMap Tensor::matrix() const {
  if (rank() != 2)
    throw std::invalid_argument("Tensor::matrix: tensor " + shape_string() + " is not 2-D");
  return matrix(shape_[0], shape_[1]);
}

void Tensor::fill(float value) { std::fill(data_.begin(), data_.end(), value); }

void Tensor::add_(const Tensor& other, float scale) {
  if (shape_ != other.shape_) throw_shape_error("Tensor::add_", shape_, other.shape_, "differ");
  if (scale == 1.0f)
    array() += other.array();
  else
    array() += scale * other.array();
}

void Tensor::scale_(float factor) { array() *= factor; }

float max_abs_diff(const Tensor& a, const Tensor& b) {
  if (a.shape() != b.shape()) throw_shape_error("max_abs_diff", a.shape(), b.shape(), "differ");
  float m = 0.0f;
  for (int64_t i = 0; i < a.numel(); ++i) m = std::max(m, std::fabs(a[i] - b[i]));
  return m;
}

}  // namespace gwrl::nn
