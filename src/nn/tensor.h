// Tensor: a dense float32 array with contiguous row-major (NCHW) storage and value
// semantics (copy = deep copy, move = cheap). The storage is what autodiff, ops and
// checkpoints all share; Eigen maps give GEMM access without copies.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

#include "nn/memory.h"
#include "util/rng.h"

namespace gwrl::nn {

using Shape = std::vector<int64_t>;
using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatrixMap = Eigen::Map<RowMatrix, Eigen::Aligned16>;
using ConstMatrixMap = Eigen::Map<const RowMatrix, Eigen::Aligned16>;
using ArrayMap = Eigen::Map<Eigen::ArrayXf>;
using ConstArrayMap = Eigen::Map<const Eigen::ArrayXf>;

// "[2, 3, 4]"
std::string shape_string(const Shape& shape);
// Product of the dimensions (1 for the rank-0 shape {}); throws on negative dimensions.
int64_t shape_numel(const Shape& shape);

class Tensor {
 public:
  // An empty tensor: shape {0}, no elements (used as "absent", e.g. no bias).
  Tensor();
  explicit Tensor(Shape shape, float fill = 0.0f);

  static Tensor zeros(Shape shape) { return Tensor(std::move(shape), 0.0f); }
  static Tensor ones(Shape shape) { return Tensor(std::move(shape), 1.0f); }
  static Tensor full(Shape shape, float value) { return Tensor(std::move(shape), value); }
  static Tensor scalar(float value) { return Tensor(Shape{}, value); }
  // Contents unspecified: for outputs that are fully overwritten.
  static Tensor uninitialized(Shape shape);
  static Tensor from_data(Shape shape, const std::vector<float>& data);
  static Tensor from_storage(Shape shape, Storage data);
  static Tensor randn(Shape shape, Rng& rng);
  static Tensor uniform(Shape shape, float lo, float hi, Rng& rng);

  const Shape& shape() const { return shape_; }
  int rank() const { return static_cast<int>(shape_.size()); }
  // Size of dimension i; negative i counts from the end.
  int64_t dim(int i) const;
  int64_t numel() const { return static_cast<int64_t>(data_.size()); }
  bool empty() const { return data_.empty(); }
  std::string shape_string() const { return nn::shape_string(shape_); }

  float* data() { return data_.data(); }
  const float* data() const { return data_.data(); }
  float& operator[](int64_t i) { return data_[static_cast<size_t>(i)]; }
  float operator[](int64_t i) const { return data_[static_cast<size_t>(i)]; }
  // Value of a one-element tensor.
  float item() const;

  // Same data, new shape with the same numel (one dimension may be -1).
  Tensor reshaped(Shape shape) const&;
  Tensor reshaped(Shape shape) &&;
  // Reshapes in place (no copy).
  void reshape_inplace(Shape shape);

  // The storage seen as a rows x cols row-major matrix (rows*cols must equal numel).
  MatrixMap matrix(int64_t rows, int64_t cols);
  ConstMatrixMap matrix(int64_t rows, int64_t cols) const;
  // 2-D tensors as their own matrix.
  MatrixMap matrix();
  ConstMatrixMap matrix() const;
  ArrayMap array() { return ArrayMap(data(), numel()); }
  ConstArrayMap array() const { return ConstArrayMap(data(), numel()); }

  void fill(float value);
  void set_zero() { fill(0.0f); }
  // this += other (same shape).
  void add_(const Tensor& other, float scale = 1.0f);
  void scale_(float factor);

  std::vector<float> to_vector() const { return std::vector<float>(data_.begin(), data_.end()); }

 private:
  Shape shape_;
  Storage data_;
};

// Resolves one -1 in `shape` against `numel` and checks the product.
Shape resolve_shape(Shape shape, int64_t numel, const char* op);
// Throws std::invalid_argument("<op>: shapes [..] and [..] <what>").
[[noreturn]] void throw_shape_error(const std::string& op, const Shape& a, const Shape& b,
                                    const std::string& what);
// Normalises a possibly negative axis against rank; throws if out of range.
int normalize_axis(int axis, int rank, const char* op);
// Largest absolute elementwise difference (shapes must match).
float max_abs_diff(const Tensor& a, const Tensor& b);

}  // namespace gwrl::nn
