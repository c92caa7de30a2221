// 16-float vectors (GCC vector extensions: AVX-512 under -march=native, narrower
// instructions elsewhere) and sums in a fixed order: 16 lane partial sums over the whole
// vectors, the lanes added in order, then the tail. The order depends only on the length,
// so these sums give the same bits on every thread, in place of the scalar loops that
// could not vectorise (float addition does not reassociate).
#pragma once

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

#include <cstdint>
#include <cstring>

namespace gwrl::nn::simd {

constexpr int64_t kLanes = 16;
typedef float Vec __attribute__((vector_size(kLanes * sizeof(float))));

inline Vec load(const float* p) {
  Vec v;
  std::memcpy(&v, p, sizeof(Vec));
  return v;
}
inline void store(float* p, const Vec& v) { std::memcpy(p, &v, sizeof(Vec)); }
inline float lane_sum(const Vec& v) {
  float s = 0.0f;
  for (int64_t l = 0; l < kLanes; ++l) s += v[l];
  return s;
}

// sum_i f(i) for i < n: add_vec(acc, i) adds the terms at i..i+15 (i a multiple of kLanes)
// to the Vec acc, term(i) is the float at i in the tail. (The callbacks take the vector by
// reference: returning it by value changes the ABI without AVX-512, GWRL_NATIVE=OFF.)
template <class AddVec, class Term>
float fixed_order_sum(int64_t n, AddVec add_vec, Term term) {
  Vec acc = {};
  const int64_t whole = n / kLanes * kLanes;
  for (int64_t i = 0; i < whole; i += kLanes) add_vec(acc, i);
  float s = lane_sum(acc);
  for (int64_t i = whole; i < n; ++i) s += term(i);
  return s;
}

// sum of p[0..n)
inline float sum(const float* p, int64_t n) {
  return fixed_order_sum(
      n, [&](Vec& acc, int64_t i) { acc += load(p + i); }, [&](int64_t i) { return p[i]; });
}
// sum of (p[i] - m)^2
inline float sum_sq_dev(const float* p, int64_t n, float m) {
  return fixed_order_sum(
      n,
      [&](Vec& acc, int64_t i) {
        const Vec d = load(p + i) - m;
        acc += d * d;
      },
      [&](int64_t i) { return (p[i] - m) * (p[i] - m); });
}
// sum of a[i] * (b[i] - m)
inline float sum_prod_dev(const float* a, const float* b, int64_t n, float m) {
  return fixed_order_sum(
      n, [&](Vec& acc, int64_t i) { acc += load(a + i) * (load(b + i) - m); },
      [&](int64_t i) { return a[i] * (b[i] - m); });
}
// sum of (a[i] - b[i])^2
inline float sum_sq_diff(const float* a, const float* b, int64_t n) {
  return fixed_order_sum(
      n,
      [&](Vec& acc, int64_t i) {
        const Vec d = load(a + i) - load(b + i);
        acc += d * d;
      },
      [&](int64_t i) { return (a[i] - b[i]) * (a[i] - b[i]); });
}

}  // namespace gwrl::nn::simd

#pragma GCC diagnostic pop
