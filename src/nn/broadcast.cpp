// Broadcast shape rules and plans (numpy semantics: align trailing dims, 1 stretches).
#include "nn/broadcast.h"

#include <stdexcept>

namespace gwrl::nn::detail {

Shape broadcast_shape(const Shape& a, const Shape& b, const char* op) {
  const size_t r = std::max(a.size(), b.size());
  Shape out(r);
  for (size_t i = 0; i < r; ++i) {
    const int64_t da = i < r - a.size() ? 1 : a[i - (r - a.size())];
    const int64_t db = i < r - b.size() ? 1 : b[i - (r - b.size())];
    if (da != db && da != 1 && db != 1) throw_shape_error(op, a, b, "cannot be broadcast together");
    out[i] = da == 1 ? db : da;
  }
  return out;
}

namespace {
// Strides of `in` read at the indices of `out` (0 along stretched or missing dims).
std::vector<int64_t> broadcast_strides(const Shape& out, const Shape& in) {
  const size_t r = out.size();
  std::vector<int64_t> s(r, 0);
  int64_t stride = 1;
  for (size_t k = 0; k < in.size(); ++k) {
    const size_t i_in = in.size() - 1 - k;
    const size_t i_out = r - 1 - k;
    s[i_out] = in[i_in] == 1 ? 0 : stride;
    stride *= in[i_in];
  }
  return s;
}
}  // namespace

BroadcastPlan make_plan(const Shape& out, const Shape& a, const Shape& b) {
  BroadcastPlan p;
  p.numel = shape_numel(out);
  std::vector<int64_t> sa = broadcast_strides(out, a), sb = broadcast_strides(out, b);
  for (size_t i = 0; i < out.size(); ++i) {
    if (out[i] == 1) continue;  // size-1 dims carry no iteration
    if (!p.sizes.empty()) {
      const int64_t n = out[i];
      // Merge with the previous dim when both operands are contiguous across the pair.
      if (p.sa.back() == sa[i] * n && p.sb.back() == sb[i] * n) {
        p.sizes.back() *= n;
        p.sa.back() = sa[i];
        p.sb.back() = sb[i];
        continue;
      }
    }
    p.sizes.push_back(out[i]);
    p.sa.push_back(sa[i]);
    p.sb.push_back(sb[i]);
  }
  if (p.sizes.empty()) {
    p.sizes = {1};
    p.sa = {0};
    p.sb = {0};
  }
  return p;
}

void accumulate_reduced(Tensor& dst, const Tensor& g) {
  if (dst.shape() == g.shape()) {
    dst.add_(g);
    return;
  }
  const BroadcastPlan plan = make_plan(g.shape(), g.shape(), dst.shape());
  const float* pg = g.data();
  float* pd = dst.data();
  broadcast_loop(plan, [&](int64_t o, int64_t ig, int64_t id, int64_t len, int64_t sg, int64_t sd) {
    (void)o;
    if (sd == 0) {
      float acc = 0.0f;
      for (int64_t i = 0; i < len; ++i) acc += pg[ig + i * sg];
      pd[id] += acc;
    } else {
      for (int64_t i = 0; i < len; ++i) pd[id + i * sd] += pg[ig + i * sg];
    }
  });
}

}  // namespace gwrl::nn::detail
