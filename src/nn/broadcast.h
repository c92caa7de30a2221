// Internal: numpy-style broadcasting loops shared by the elementwise ops. Adjacent dims that
// are laid out compatibly in every operand are merged so inner loops stay long.
#pragma once

#include <vector>

#include "nn/tensor.h"

namespace gwrl::nn::detail {

struct BroadcastPlan {
  std::vector<int64_t> sizes;   // coalesced output dims (at least one)
  std::vector<int64_t> sa, sb;  // element strides of a and b in those dims (0 = broadcast)
  int64_t numel = 1;
};

Shape broadcast_shape(const Shape& a, const Shape& b, const char* op);
// Plan for reading a and b at every index of `out` (both must broadcast to out).
BroadcastPlan make_plan(const Shape& out, const Shape& a, const Shape& b);

// Calls inner(out_offset, a_offset, b_offset, length, a_stride, b_stride) per inner run.
template <class Inner>
void broadcast_loop(const BroadcastPlan& p, Inner&& inner) {
  const int r = static_cast<int>(p.sizes.size());
  const int64_t len = p.sizes[r - 1];
  if (len == 0 || p.numel == 0) return;
  const int64_t outer = p.numel / len;
  std::vector<int64_t> idx(r, 0);
  int64_t oa = 0, ob = 0;
  for (int64_t o = 0; o < outer; ++o) {
    inner(o * len, oa, ob, len, p.sa[r - 1], p.sb[r - 1]);
    for (int d = r - 2; d >= 0; --d) {
      oa += p.sa[d];
      ob += p.sb[d];
      if (++idx[d] < p.sizes[d]) break;
      oa -= p.sa[d] * p.sizes[d];
      ob -= p.sb[d] * p.sizes[d];
      idx[d] = 0;
    }
  }
}

// out[i] = f(a[.], b[.]) over the broadcast shape.
template <class F>
Tensor broadcast_apply(const Tensor& a, const Tensor& b, const char* op, F f);

// dst (shape `dst`) += g reduced over the broadcast dims (g has the broadcast shape).
void accumulate_reduced(Tensor& dst, const Tensor& g);

}  // namespace gwrl::nn::detail

#include "nn/threads.h"

namespace gwrl::nn::detail {

template <class F>
Tensor broadcast_apply(const Tensor& a, const Tensor& b, const char* op, F f) {
  if (a.shape() == b.shape()) {
    Tensor out = Tensor::uninitialized(a.shape());
    const float* pa = a.data();
    const float* pb = b.data();
    float* po = out.data();
    parallel_chunks(a.numel(), 1 << 15, [&](int64_t begin, int64_t end) {
      for (int64_t i = begin; i < end; ++i) po[i] = f(pa[i], pb[i]);
    });
    return out;
  }
  Tensor out = Tensor::uninitialized(broadcast_shape(a.shape(), b.shape(), op));
  const BroadcastPlan plan = make_plan(out.shape(), a.shape(), b.shape());
  const float* pa = a.data();
  const float* pb = b.data();
  float* po = out.data();
  broadcast_loop(plan, [&](int64_t o, int64_t ia, int64_t ib, int64_t len, int64_t sa, int64_t sb) {
    for (int64_t i = 0; i < len; ++i) po[o + i] = f(pa[ia + i * sa], pb[ib + i * sb]);
  });
  return out;
}

}  // namespace gwrl::nn::detail
