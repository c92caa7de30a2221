// Shape ops: concat, slice, reshape, flatten, zero padding and per-row picking.
#include <cstring>
#include <stdexcept>

#include "nn/ops.h"

namespace gwrl::nn {
namespace {

struct Split {
  int64_t outer = 1, inner = 1;  // product of dims before / after the axis
};

Split split_at(const Shape& s, int axis) {
  Split v;
  for (int i = 0; i < axis; ++i) v.outer *= s[i];
  for (size_t i = axis + 1; i < s.size(); ++i) v.inner *= s[i];
  return v;
}

}  // namespace

Var concat(const std::vector<Var>& xs, int axis) {
  if (xs.empty()) throw std::invalid_argument("concat: no inputs");
  const Shape& s0 = xs[0].shape();
  const int a = normalize_axis(axis, static_cast<int>(s0.size()), "concat");
  Shape out_shape = s0;
  out_shape[a] = 0;
  std::vector<int64_t> sizes;
  for (const Var& x : xs) {
    const Shape& s = x.shape();
    bool ok = s.size() == s0.size();
    for (size_t i = 0; ok && i < s.size(); ++i) ok = (static_cast<int>(i) == a) || s[i] == s0[i];
    if (!ok) throw_shape_error("concat", s0, s, "differ outside axis " + std::to_string(a));
    sizes.push_back(s[a]);
    out_shape[a] += s[a];
  }
  const Split v = split_at(s0, a);
  Tensor y = Tensor::uninitialized(out_shape);
  const int64_t row = out_shape[a] * v.inner;
  int64_t offset = 0;
  for (size_t j = 0; j < xs.size(); ++j) {
    const int64_t len = sizes[j] * v.inner;
    const float* src = xs[j].value().data();
    for (int64_t o = 0; o < v.outer; ++o)
      std::memcpy(y.data() + o * row + offset, src + o * len, len * sizeof(float));
    offset += len;
  }
  return make_op_result(std::move(y), xs, [v, sizes, row](Node& self) {
    int64_t off = 0;
    for (size_t j = 0; j < sizes.size(); ++j) {
      const int64_t len = sizes[j] * v.inner;
      if (self.needs_grad(j)) {
        float* dst = self.parent_grad(j).data();
        const float* g = self.grad.data();
        for (int64_t o = 0; o < v.outer; ++o)
          for (int64_t i = 0; i < len; ++i) dst[o * len + i] += g[o * row + off + i];
      }
      off += len;
    }
  });
}

Var slice(const Var& x, int axis, int64_t begin, int64_t end) {
  const int a = normalize_axis(axis, x.rank(), "slice");
  const Shape& s = x.shape();
  if (begin < 0 || end > s[a] || begin > end) {
    throw std::invalid_argument("slice: range [" + std::to_string(begin) + ", " +
                                std::to_string(end) + ") out of bounds for axis " +
                                std::to_string(a) + " of " + shape_string(s));
  }
  Shape out_shape = s;
  out_shape[a] = end - begin;
  const Split v = split_at(s, a);
  const int64_t in_row = s[a] * v.inner, len = (end - begin) * v.inner, off = begin * v.inner;
  Tensor y = Tensor::uninitialized(out_shape);
  const float* src = x.value().data();
  for (int64_t o = 0; o < v.outer; ++o)
    std::memcpy(y.data() + o * len, src + o * in_row + off, len * sizeof(float));
  return make_op_result(std::move(y), {x}, [v, in_row, len, off](Node& self) {
    float* dst = self.parent_grad(0).data();
    const float* g = self.grad.data();
    for (int64_t o = 0; o < v.outer; ++o)
      for (int64_t i = 0; i < len; ++i) dst[o * in_row + off + i] += g[o * len + i];
  });
}

Var reshape(const Var& x, Shape shape) {
  Tensor y = x.value().reshaped(std::move(shape));
  return make_op_result(std::move(y), {x}, [](Node& self) {
    Tensor& gx = self.parent_grad(0);
    gx.array() += self.grad.array();
  });
}

Var flatten(const Var& x) {
  if (x.rank() < 1) throw std::invalid_argument("flatten: rank-0 input");
  return reshape(x, {x.dim(0), -1});
}

Var pad2d(const Var& x, int left, int right, int top, int bottom) {
  if (x.rank() != 4)
    throw std::invalid_argument("pad2d: expects [N, C, H, W], got " + x.shape_string());
  if (left < 0 || right < 0 || top < 0 || bottom < 0)
    throw std::invalid_argument("pad2d: negative padding");
  const Shape& s = x.shape();
  const int64_t planes = s[0] * s[1], h = s[2], w = s[3];
  const int64_t ho = h + top + bottom, wo = w + left + right;
  Tensor y(Shape{s[0], s[1], ho, wo}, 0.0f);
  const float* src = x.value().data();
  for (int64_t p = 0; p < planes; ++p)
    for (int64_t r = 0; r < h; ++r)
      std::memcpy(y.data() + (p * ho + r + top) * wo + left, src + (p * h + r) * w,
                  w * sizeof(float));
  return make_op_result(std::move(y), {x}, [planes, h, w, ho, wo, top, left](Node& self) {
    float* dst = self.parent_grad(0).data();
    const float* g = self.grad.data();
    for (int64_t p = 0; p < planes; ++p)
      for (int64_t r = 0; r < h; ++r)
        for (int64_t c = 0; c < w; ++c)
          dst[(p * h + r) * w + c] += g[(p * ho + r + top) * wo + left + c];
  });
}

Var pick(const Var& x, const std::vector<int>& indices) {
  if (x.rank() != 2) throw std::invalid_argument("pick: expects [N, K], got " + x.shape_string());
  const int64_t n = x.dim(0), k = x.dim(1);
  if (static_cast<int64_t>(indices.size()) != n) {
    throw std::invalid_argument("pick: " + std::to_string(indices.size()) + " indices for " +
                                x.shape_string());
  }
  Tensor y(Shape{n});
  for (int64_t i = 0; i < n; ++i) {
    if (indices[i] < 0 || indices[i] >= k) {
      throw std::invalid_argument("pick: index " + std::to_string(indices[i]) +
                                  " out of range for " + x.shape_string());
    }
    y[i] = x.value()[i * k + indices[i]];
  }
  return make_op_result(std::move(y), {x}, [indices, k](Node& self) {
    Tensor& gx = self.parent_grad(0);
    for (size_t i = 0; i < indices.size(); ++i)
      gx[static_cast<int64_t>(i) * k + indices[i]] += self.grad[i];
  });
}

}  // namespace gwrl::nn
