// Broadcasting binary ops, scalar ops and elementwise activations with their gradients.
#include <cmath>
#include <stdexcept>

#include "nn/broadcast.h"
#include "nn/ops.h"
#include "nn/threads.h"

namespace gwrl::nn {
namespace {

constexpr int64_t kGrain = 1 << 15;

template <class F>
Tensor map_unary(const Tensor& x, F f) {
  Tensor out = Tensor::uninitialized(x.shape());
  const float* px = x.data();
  float* po = out.data();
  parallel_chunks(x.numel(), kGrain, [&](int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) po[i] = f(px[i]);
  });
  return out;
}

// Unary op whose derivative is d(x, y); gradient in += g * d(x, y).
template <class F, class D>
Var unary_op(const Var& x, F f, D d) {
  Tensor y = map_unary(x.value(), f);
  return make_op_result(std::move(y), {x}, [d](Node& self) {
    const float* g = self.grad.data();
    const float* px = self.parent_value(0).data();
    const float* py = self.value.data();
    float* gx = self.parent_grad(0).data();
    parallel_chunks(self.value.numel(), kGrain, [&](int64_t b, int64_t e) {
      for (int64_t i = b; i < e; ++i) gx[i] += g[i] * d(px[i], py[i]);
    });
  });
}

// dst += g * other (other broadcast to g), reduced to dst's shape.
void accumulate_product(Tensor& dst, const Tensor& g, const Tensor& other, float sign) {
  Tensor t = detail::broadcast_apply(g, other, "mul backward",
                                     [sign](float u, float v) { return sign * u * v; });
  detail::accumulate_reduced(dst, t);
}

}  // namespace

Shape broadcast_shape(const Shape& a, const Shape& b, const char* op) {
  return detail::broadcast_shape(a, b, op);
}

Var add(const Var& a, const Var& b) {
  Tensor y =
      detail::broadcast_apply(a.value(), b.value(), "add", [](float u, float v) { return u + v; });
  return make_op_result(std::move(y), {a, b}, [](Node& self) {
    for (size_t i = 0; i < 2; ++i)
      if (self.needs_grad(i)) detail::accumulate_reduced(self.parent_grad(i), self.grad);
  });
}

Var sub(const Var& a, const Var& b) {
  Tensor y =
      detail::broadcast_apply(a.value(), b.value(), "sub", [](float u, float v) { return u - v; });
  return make_op_result(std::move(y), {a, b}, [](Node& self) {
    if (self.needs_grad(0)) detail::accumulate_reduced(self.parent_grad(0), self.grad);
    if (self.needs_grad(1)) {
      Tensor ng = self.grad;
      ng.scale_(-1.0f);
      detail::accumulate_reduced(self.parent_grad(1), ng);
    }
  });
}

Var mul(const Var& a, const Var& b) {
  Tensor y =
      detail::broadcast_apply(a.value(), b.value(), "mul", [](float u, float v) { return u * v; });
  return make_op_result(std::move(y), {a, b}, [](Node& self) {
    if (self.needs_grad(0))
      accumulate_product(self.parent_grad(0), self.grad, self.parent_value(1), 1.0f);
    if (self.needs_grad(1))
      accumulate_product(self.parent_grad(1), self.grad, self.parent_value(0), 1.0f);
  });
}

Var div(const Var& a, const Var& b) {
  Tensor y =
      detail::broadcast_apply(a.value(), b.value(), "div", [](float u, float v) { return u / v; });
  return make_op_result(std::move(y), {a, b}, [](Node& self) {
    const Tensor& bv = self.parent_value(1);
    if (self.needs_grad(0)) {
      Tensor t = detail::broadcast_apply(self.grad, bv, "div backward",
                                         [](float g, float v) { return g / v; });
      detail::accumulate_reduced(self.parent_grad(0), t);
    }
    if (self.needs_grad(1)) {
      // d(a/b)/db = -y / b
      Tensor gy = detail::broadcast_apply(self.grad, self.value, "div backward",
                                          [](float g, float v) { return -g * v; });
      Tensor t =
          detail::broadcast_apply(gy, bv, "div backward", [](float g, float v) { return g / v; });
      detail::accumulate_reduced(self.parent_grad(1), t);
    }
  });
}

namespace {
// Gradient share of `a` in min/max: 1 where a wins, 0.5 on ties, 0 where b wins.
template <bool kMin>
Var extremum(const Var& a, const Var& b, const char* name) {
  Tensor y = detail::broadcast_apply(a.value(), b.value(), name, [](float u, float v) {
    return kMin ? (u < v ? u : v) : (u > v ? u : v);
  });
  return make_op_result(std::move(y), {a, b}, [name](Node& self) {
    const Tensor& av = self.parent_value(0);
    const Tensor& bv = self.parent_value(1);
    for (size_t k = 0; k < 2; ++k) {
      if (!self.needs_grad(k)) continue;
      // share of operand k at each output position
      Tensor share = detail::broadcast_apply(av, bv, name, [k](float u, float v) {
        if (u == v) return 0.5f;
        const bool a_wins = kMin ? u < v : u > v;
        return (a_wins == (k == 0)) ? 1.0f : 0.0f;
      });
      accumulate_product(self.parent_grad(k), self.grad, share, 1.0f);
    }
  });
}
}  // namespace

Var minimum(const Var& a, const Var& b) { return extremum<true>(a, b, "minimum"); }
Var maximum(const Var& a, const Var& b) { return extremum<false>(a, b, "maximum"); }

Var add_scalar(const Var& x, float s) {
  return unary_op(
      x, [s](float v) { return v + s; }, [](float, float) { return 1.0f; });
}
Var mul_scalar(const Var& x, float s) {
  return unary_op(
      x, [s](float v) { return v * s; }, [s](float, float) { return s; });
}
Var rsub_scalar(float s, const Var& x) {
  return unary_op(
      x, [s](float v) { return s - v; }, [](float, float) { return -1.0f; });
}
Var rdiv_scalar(float s, const Var& x) {
  return unary_op(
      x, [s](float v) { return s / v; }, [](float v, float y) { return -y / v; });
}
Var pow_scalar(const Var& x, float p) {
  return unary_op(
      x, [p](float v) { return std::pow(v, p); },
      [p](float v, float) { return p * std::pow(v, p - 1.0f); });
}
Var neg(const Var& x) {
  return unary_op(
      x, [](float v) { return -v; }, [](float, float) { return -1.0f; });
}
Var exp(const Var& x) {
  return unary_op(
      x, [](float v) { return std::exp(v); }, [](float, float y) { return y; });
}
Var log(const Var& x) {
  return unary_op(
      x, [](float v) { return std::log(v); }, [](float v, float) { return 1.0f / v; });
}
Var relu(const Var& x) {
  return unary_op(
      x, [](float v) { return v > 0.0f ? v : 0.0f; },
      [](float v, float) { return v > 0.0f ? 1.0f : 0.0f; });
}
Var tanh(const Var& x) {
  return unary_op(
      x, [](float v) { return std::tanh(v); }, [](float, float y) { return 1.0f - y * y; });
}
Var sigmoid(const Var& x) {
  return unary_op(
      x, [](float v) { return 1.0f / (1.0f + std::exp(-v)); },
      [](float, float y) { return y * (1.0f - y); });
}
Var square(const Var& x) {
  return unary_op(
      x, [](float v) { return v * v; }, [](float v, float) { return 2.0f * v; });
}
Var sqrt(const Var& x) {
  return unary_op(
      x, [](float v) { return std::sqrt(v); }, [](float, float y) { return 0.5f / y; });
}
Var abs(const Var& x) {
  return unary_op(
      x, [](float v) { return std::fabs(v); },
      [](float v, float) { return v > 0.0f ? 1.0f : (v < 0.0f ? -1.0f : 0.0f); });
}
Var clamp(const Var& x, float lo, float hi) {
  if (lo > hi) throw std::invalid_argument("clamp: lo > hi");
  return unary_op(
      x, [lo, hi](float v) { return v < lo ? lo : (v > hi ? hi : v); },
      [lo, hi](float v, float) { return (v >= lo && v <= hi) ? 1.0f : 0.0f; });
}

Var operator+(const Var& a, const Var& b) { return add(a, b); }
Var operator-(const Var& a, const Var& b) { return sub(a, b); }
Var operator*(const Var& a, const Var& b) { return mul(a, b); }
Var operator/(const Var& a, const Var& b) { return div(a, b); }
Var operator+(const Var& a, float s) { return add_scalar(a, s); }
Var operator-(const Var& a, float s) { return add_scalar(a, -s); }
Var operator*(const Var& a, float s) { return mul_scalar(a, s); }
Var operator/(const Var& a, float s) { return mul_scalar(a, 1.0f / s); }
Var operator+(float s, const Var& a) { return add_scalar(a, s); }
Var operator-(float s, const Var& a) { return rsub_scalar(s, a); }
Var operator*(float s, const Var& a) { return mul_scalar(a, s); }
Var operator/(float s, const Var& a) { return rdiv_scalar(s, a); }
Var operator-(const Var& a) { return neg(a); }

}  // namespace gwrl::nn
