// Reductions (sum, mean), softmax / log-softmax and L2 normalisation along an axis. Every
// axis op views x as [outer, n, inner] with n the reduced axis.
#include <cmath>
#include <stdexcept>

#include "nn/ops.h"
#include "nn/threads.h"

namespace gwrl::nn {
namespace {

struct AxisView {
  int64_t outer = 1, n = 1, inner = 1;
};

AxisView axis_view(const Shape& s, int axis) {
  AxisView v;
  for (int i = 0; i < axis; ++i) v.outer *= s[i];
  v.n = s[axis];
  for (size_t i = axis + 1; i < s.size(); ++i) v.inner *= s[i];
  return v;
}

Shape reduced_shape(const Shape& s, int axis, bool keepdim) {
  Shape out = s;
  if (keepdim)
    out[axis] = 1;
  else
    out.erase(out.begin() + axis);
  return out;
}

// out[o, i] = scale * sum_k x[o, k, i]
Tensor reduce_axis(const Tensor& x, int axis, bool keepdim, float scale) {
  const AxisView v = axis_view(x.shape(), axis);
  Tensor out(reduced_shape(x.shape(), axis, keepdim), 0.0f);
  const float* px = x.data();
  float* po = out.data();
  parallel_chunks(v.outer, std::max<int64_t>(1, 16384 / std::max<int64_t>(1, v.n * v.inner)),
                  [&](int64_t b, int64_t e) {
                    for (int64_t o = b; o < e; ++o) {
                      float* dst = po + o * v.inner;
                      for (int64_t k = 0; k < v.n; ++k) {
                        const float* src = px + (o * v.n + k) * v.inner;
                        for (int64_t i = 0; i < v.inner; ++i) dst[i] += src[i];
                      }
                      for (int64_t i = 0; i < v.inner; ++i) dst[i] *= scale;
                    }
                  });
  return out;
}

// gx[o, k, i] += scale * g[o, i]
void expand_axis_into(Tensor& gx, const Tensor& g, const AxisView& v, float scale) {
  const float* pg = g.data();
  float* px = gx.data();
  parallel_chunks(v.outer, std::max<int64_t>(1, 16384 / std::max<int64_t>(1, v.n * v.inner)),
                  [&](int64_t b, int64_t e) {
                    for (int64_t o = b; o < e; ++o)
                      for (int64_t k = 0; k < v.n; ++k) {
                        float* dst = px + (o * v.n + k) * v.inner;
                        const float* src = pg + o * v.inner;
                        for (int64_t i = 0; i < v.inner; ++i) dst[i] += scale * src[i];
                      }
                  });
}

Var reduce_all(const Var& x, float scale) {
  double acc = 0.0;
  const float* p = x.value().data();
  const int64_t n = x.numel();
  for (int64_t i = 0; i < n; ++i) acc += p[i];
  return make_op_result(Tensor::scalar(static_cast<float>(acc * scale)), {x}, [scale](Node& self) {
    const float g = self.grad[0] * scale;
    self.parent_grad(0).array() += g;
  });
}

Var reduce_along(const Var& x, int axis, bool keepdim, bool average, const char* name) {
  const int a = normalize_axis(axis, x.rank(), name);
  const AxisView v = axis_view(x.shape(), a);
  const float scale = average ? 1.0f / static_cast<float>(v.n) : 1.0f;
  return make_op_result(reduce_axis(x.value(), a, keepdim, scale), {x}, [v, scale](Node& self) {
    expand_axis_into(self.parent_grad(0), self.grad, v, scale);
  });
}

// Runs f(row pointer, stride) over every (outer, inner) line along the axis.
template <class F>
void for_each_line(const AxisView& v, F f) {
  parallel_chunks(v.outer * v.inner, std::max<int64_t>(1, 4096 / std::max<int64_t>(1, v.n)),
                  [&](int64_t b, int64_t e) {
                    for (int64_t line = b; line < e; ++line) {
                      const int64_t o = line / v.inner, i = line % v.inner;
                      f(o * v.n * v.inner + i, v.inner);
                    }
                  });
}

}  // namespace

Var sum(const Var& x) { return reduce_all(x, 1.0f); }
Var mean(const Var& x) {
  if (x.numel() == 0) throw std::invalid_argument("mean: empty tensor");
  return reduce_all(x, 1.0f / static_cast<float>(x.numel()));
}
Var sum(const Var& x, int axis, bool keepdim) {
  return reduce_along(x, axis, keepdim, false, "sum");
}
Var mean(const Var& x, int axis, bool keepdim) {
  return reduce_along(x, axis, keepdim, true, "mean");
}

Var softmax(const Var& x, int axis) {
  const int a = normalize_axis(axis, x.rank(), "softmax");
  const AxisView v = axis_view(x.shape(), a);
  Tensor y = Tensor::uninitialized(x.shape());
  const float* px = x.value().data();
  float* py = y.data();
  for_each_line(v, [&](int64_t base, int64_t st) {
    float m = px[base];
    for (int64_t k = 1; k < v.n; ++k) m = std::max(m, px[base + k * st]);
    float s = 0.0f;
    for (int64_t k = 0; k < v.n; ++k) s += (py[base + k * st] = std::exp(px[base + k * st] - m));
    const float inv = 1.0f / s;
    for (int64_t k = 0; k < v.n; ++k) py[base + k * st] *= inv;
  });
  return make_op_result(std::move(y), {x}, [v](Node& self) {
    const float* g = self.grad.data();
    const float* y = self.value.data();
    float* gx = self.parent_grad(0).data();
    for_each_line(v, [&](int64_t base, int64_t st) {
      float dot = 0.0f;
      for (int64_t k = 0; k < v.n; ++k) dot += g[base + k * st] * y[base + k * st];
      for (int64_t k = 0; k < v.n; ++k)
        gx[base + k * st] += y[base + k * st] * (g[base + k * st] - dot);
    });
  });
}

Var log_softmax(const Var& x, int axis) {
  const int a = normalize_axis(axis, x.rank(), "log_softmax");
  const AxisView v = axis_view(x.shape(), a);
  Tensor y = Tensor::uninitialized(x.shape());
  const float* px = x.value().data();
  float* py = y.data();
  for_each_line(v, [&](int64_t base, int64_t st) {
    float m = px[base];
    for (int64_t k = 1; k < v.n; ++k) m = std::max(m, px[base + k * st]);
    float s = 0.0f;
    for (int64_t k = 0; k < v.n; ++k) s += std::exp(px[base + k * st] - m);
    const float lse = m + std::log(s);
    for (int64_t k = 0; k < v.n; ++k) py[base + k * st] = px[base + k * st] - lse;
  });
  return make_op_result(std::move(y), {x}, [v](Node& self) {
    const float* g = self.grad.data();
    const float* y = self.value.data();
    float* gx = self.parent_grad(0).data();
    for_each_line(v, [&](int64_t base, int64_t st) {
      float gs = 0.0f;
      for (int64_t k = 0; k < v.n; ++k) gs += g[base + k * st];
      for (int64_t k = 0; k < v.n; ++k)
        gx[base + k * st] += g[base + k * st] - std::exp(y[base + k * st]) * gs;
    });
  });
}

Var l2_normalize(const Var& x, int axis, float eps) {
  const int a = normalize_axis(axis, x.rank(), "l2_normalize");
  const AxisView v = axis_view(x.shape(), a);
  Tensor y = Tensor::uninitialized(x.shape());
  Tensor norms(Shape{v.outer * v.inner});
  const float* px = x.value().data();
  float* py = y.data();
  float* pn = norms.data();
  for_each_line(v, [&](int64_t base, int64_t st) {
    float s = 0.0f;
    for (int64_t k = 0; k < v.n; ++k) s += px[base + k * st] * px[base + k * st];
    const float norm = std::sqrt(s);
    const int64_t line = (base / (v.n * v.inner)) * v.inner + base % v.inner;
    pn[line] = norm;
    const float inv = 1.0f / std::max(norm, eps);
    for (int64_t k = 0; k < v.n; ++k) py[base + k * st] = px[base + k * st] * inv;
  });
  return make_op_result(std::move(y), {x}, [v, eps, norms = std::move(norms)](Node& self) {
    const float* g = self.grad.data();
    const float* y = self.value.data();
    const float* pn = norms.data();
    float* gx = self.parent_grad(0).data();
    for_each_line(v, [&](int64_t base, int64_t st) {
      const int64_t line = (base / (v.n * v.inner)) * v.inner + base % v.inner;
      const float norm = pn[line];
      const float inv = 1.0f / std::max(norm, eps);
      // Below eps the denominator is the constant eps, so only the direct term remains.
      float dot = 0.0f;
      if (norm > eps)
        for (int64_t k = 0; k < v.n; ++k) dot += g[base + k * st] * y[base + k * st];
      for (int64_t k = 0; k < v.n; ++k)
        gx[base + k * st] += (g[base + k * st] - y[base + k * st] * dot) * inv;
    });
  });
}

}  // namespace gwrl::nn
