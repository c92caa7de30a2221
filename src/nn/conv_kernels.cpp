// Patch-matrix (im2row / im2col, col2im) + GEMM convolution kernels (the Caffe/PyTorch CPU
// approach), and direct loops where a GEMM would be skinny; the references are in
// conv_reference.cpp. Layouts: cols is [C*kh*kw, nb*Ho*Wo] row-major,
// columns ordered (n, oh, ow); rows is its transpose, [nb*Ho*Wo, C*kh*kw] row-major.
// GCC 12 reports false -Wmaybe-uninitialized inside Eigen's AVX-512 GEMM kernels.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include "nn/conv_kernels.h"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <stdexcept>
#include <string>

#include "nn/conv_direct.h"
#include "nn/conv_geom.h"
#include "nn/gemm.h"
#include "nn/threads.h"

namespace gwrl::nn {

using namespace conv_detail;

namespace {

using Map = Eigen::Map<RowMatrix>;
using ConstMap = Eigen::Map<const RowMatrix>;

// Up to this many floats in the column buffer per chunk (64 MiB by default): large GEMMs,
// bounded memory.
std::atomic<int64_t> g_max_col_floats{int64_t{16} << 20};

int64_t chunk_size(const ConvGeom& g, int64_t n, int64_t max_floats) {
  const int64_t per = std::max<int64_t>(1, g.ck() * g.grid());
  return std::clamp<int64_t>(max_floats / per, 1, std::max<int64_t>(1, n));
}

int64_t chunk_size(const ConvGeom& g, int64_t n) {
  return chunk_size(g, n, g_max_col_floats.load());
}

// The forward pass writes its patch rows and reads them straight back in the GEMM, so it
// keeps them in cache (1 MiB): Factory's 128x128 first convs at batch 256 ran at 60% of
// their batch-1 speed with the 64 MiB workspace-sized chunk.
int64_t forward_chunk_size(const ConvGeom& g, int64_t n) {
  return chunk_size(g, n, std::min<int64_t>(g_max_col_floats.load(), int64_t{1} << 18));
}

// Valid grid columns [lo, hi) for kernel column kj: 0 <= ow*s - p + kj < w.
void valid_range(int64_t w, int64_t s, int64_t p, int64_t k, int64_t wo, int64_t& lo, int64_t& hi) {
  const int64_t a = p - k;  // ow*s >= a
  lo = a <= 0 ? 0 : (a + s - 1) / s;
  const int64_t b = w - 1 + p - k;  // ow*s <= b
  hi = b < 0 ? 0 : std::min<int64_t>(wo, b / s + 1);
  lo = std::min(lo, hi);
}

void im2col(const float* x, const ConvGeom& g, int64_t nb, float* cols) {
  const int64_t P = g.grid(), ld = nb * P, kk = g.kh * g.kw;
  parallel_chunks(g.ck(), std::max<int64_t>(1, 16384 / std::max<int64_t>(1, ld)),
                  [&](int64_t rb, int64_t re) {
                    for (int64_t r = rb; r < re; ++r) {
                      const int64_t c = r / kk, ki = (r / g.kw) % g.kh, kj = r % g.kw;
                      int64_t lo, hi;
                      valid_range(g.w, g.s, g.p, kj, g.wo, lo, hi);
                      for (int64_t n = 0; n < nb; ++n) {
                        const float* plane = x + n * g.image() + c * g.h * g.w;
                        for (int64_t oh = 0; oh < g.ho; ++oh) {
                          float* dst = cols + r * ld + n * P + oh * g.wo;
                          const int64_t ih = oh * g.s - g.p + ki;
                          if (ih < 0 || ih >= g.h) {
                            std::fill(dst, dst + g.wo, 0.0f);
                            continue;
                          }
                          const float* src = plane + ih * g.w - g.p + kj;
                          std::fill(dst, dst + lo, 0.0f);
                          if (g.s == 1)
                            std::memcpy(dst + lo, src + lo, (hi - lo) * sizeof(float));
                          else
                            for (int64_t ow = lo; ow < hi; ++ow) dst[ow] = src[ow * g.s];
                          std::fill(dst + hi, dst + g.wo, 0.0f);
                        }
                      }
                    }
                  });
}

// The patch matrix of a convolution: rows [nb*P, C*kh*kw] row-major, one row per grid
// pixel ordered (n, oh, ow), columns ordered (c, ki, kj) like the weight's. Each (c, ki)
// piece of a row is kw adjacent taps of the zero-padded input, a plain copy, where im2col's
// rows are stride-s gathers of wo taps that cost far more than the GEMM on small grids
// (the encoder's stride-2 convs at policy batch sizes; measured 2x the GEMM's time).
// `padded` is [nb, C, h+2p, w+2p] scratch, unused when p == 0.
// K > 0 is kw known at compile time (the copies then unroll); 0 reads it from g.
template <int64_t K>
void im2row_rows(const float* xp, const ConvGeom& g, int64_t hp, int64_t wp, int64_t rb, int64_t re,
                 float* rows) {
  const int64_t P = g.grid(), ck = g.ck(), kw = K > 0 ? K : g.kw;
  for (int64_t r = rb; r < re; ++r) {
    const int64_t n = r / P, oh = (r % P) / g.wo, ow = r % g.wo;
    const float* origin = xp + n * g.c * hp * wp + oh * g.s * wp + ow * g.s;
    float* dst = rows + r * ck;
    for (int64_t c = 0; c < g.c; ++c)
      for (int64_t ki = 0; ki < g.kh; ++ki, dst += kw)
        std::copy_n(origin + (c * hp + ki) * wp, kw, dst);
  }
}

void im2row(const float* x, const ConvGeom& g, int64_t nb, float* padded, float* rows) {
  const int64_t hp = g.h + 2 * g.p, wp = g.w + 2 * g.p;
  const float* xp = x;
  if (g.p > 0) {
    parallel_chunks(nb * g.c, std::max<int64_t>(1, 16384 / (hp * wp)), [&](int64_t qb, int64_t qe) {
      for (int64_t q = qb; q < qe; ++q) {
        float* plane = padded + q * hp * wp;
        std::fill(plane, plane + hp * wp, 0.0f);
        for (int64_t ih = 0; ih < g.h; ++ih)
          std::memcpy(plane + (ih + g.p) * wp + g.p, x + (q * g.h + ih) * g.w, g.w * sizeof(float));
      }
    });
    xp = padded;
  }
  parallel_chunks(nb * g.grid(), std::max<int64_t>(1, 16384 / g.ck()), [&](int64_t rb, int64_t re) {
    if (g.kw == 4)
      im2row_rows<4>(xp, g, hp, wp, rb, re, rows);
    else if (g.kw == 3)
      im2row_rows<3>(xp, g, hp, wp, rb, re, rows);
    else
      im2row_rows<0>(xp, g, hp, wp, rb, re, rows);
  });
}

int64_t padded_floats(const ConvGeom& g, int64_t nb) {
  return g.p > 0 ? nb * g.c * (g.h + 2 * g.p) * (g.w + 2 * g.p) : 0;
}

// x += col2im(cols); parallel over (n, c) planes, which never share output.
void col2im_add(const float* cols, const ConvGeom& g, int64_t nb, float* x) {
  const int64_t P = g.grid(), ld = nb * P;
  parallel_chunks(nb * g.c, 1, [&](int64_t qb, int64_t qe) {
    for (int64_t q = qb; q < qe; ++q) {
      const int64_t n = q / g.c, c = q % g.c;
      float* plane = x + n * g.image() + c * g.h * g.w;
      for (int64_t ki = 0; ki < g.kh; ++ki)
        for (int64_t kj = 0; kj < g.kw; ++kj) {
          const int64_t r = (c * g.kh + ki) * g.kw + kj;
          int64_t lo, hi;
          valid_range(g.w, g.s, g.p, kj, g.wo, lo, hi);
          for (int64_t oh = 0; oh < g.ho; ++oh) {
            const int64_t ih = oh * g.s - g.p + ki;
            if (ih < 0 || ih >= g.h) continue;
            const float* src = cols + r * ld + n * P + oh * g.wo;
            float* dst = plane + ih * g.w - g.p + kj;
            if (g.s == 1)
              for (int64_t ow = lo; ow < hi; ++ow) dst[ow] += src[ow];
            else
              for (int64_t ow = lo; ow < hi; ++ow) dst[ow * g.s] += src[ow];
          }
        }
    }
  });
}

// [nb, C, P] (batch-major) <-> [C, nb*P] (channel-major), for the GEMM operand layout.
void to_channel_major(const float* src, int64_t nb, int64_t c, int64_t P, float* dst) {
  parallel_chunks(nb * c, std::max<int64_t>(1, 16384 / std::max<int64_t>(1, P)),
                  [&](int64_t b, int64_t e) {
                    for (int64_t q = b; q < e; ++q) {
                      const int64_t n = q / c, ch = q % c;
                      std::memcpy(dst + ch * nb * P + n * P, src + q * P, P * sizeof(float));
                    }
                  });
}

void from_channel_major_add(const float* src, int64_t nb, int64_t c, int64_t P, float* dst,
                            bool add) {
  parallel_chunks(nb * c, std::max<int64_t>(1, 16384 / std::max<int64_t>(1, P)),
                  [&](int64_t b, int64_t e) {
                    for (int64_t q = b; q < e; ++q) {
                      const int64_t n = q / c, ch = q % c;
                      const float* s = src + ch * nb * P + n * P;
                      float* d = dst + q * P;
                      if (add)
                        for (int64_t i = 0; i < P; ++i) d[i] += s[i];
                      else
                        std::memcpy(d, s, P * sizeof(float));
                    }
                  });
}

// ---- kernel choice -------------------------------------------------------------------

std::atomic<ConvPath> g_path{ConvPath::kAuto};

bool use_direct(const ConvGeom& g, int64_t out_channels) {
  switch (g_path.load()) {
    case ConvPath::kGemm:
      return false;
    case ConvPath::kDirect:
      return direct_conv_supported(g);
    default:
      return direct_conv_preferred(g, out_channels);
  }
}

// A transposed conv of a 1x1 input without padding (the decoder's first layer, latent ->
// k x k map) writes each output pixel from exactly one tap: y[N, Co*k*k] = x[N, Ci] W.
bool is_pointwise_expand(const Tensor& x, int padding, int output_padding) {
  return x.dim(2) == 1 && x.dim(3) == 1 && padding == 0 && output_padding == 0;
}

}  // namespace

void set_conv_path(ConvPath path) { g_path = path; }
ConvPath conv_path() { return g_path.load(); }

void set_conv_workspace_limit(int64_t floats) { g_max_col_floats = std::max<int64_t>(1, floats); }
int64_t conv_workspace_limit() { return g_max_col_floats.load(); }

int64_t conv_output_size(int64_t in, int64_t k, int stride, int padding) {
  // A kernel wider than the padded input has no valid position (PyTorch refuses it too);
  // C++ division would round -1/3 up to 0 and report one output.
  if (in + 2 * padding < k) return 0;
  return (in + 2 * padding - k) / stride + 1;
}

int64_t conv_transpose_output_size(int64_t in, int64_t k, int stride, int padding,
                                   int output_padding) {
  return (in - 1) * stride - 2 * padding + k + output_padding;
}

Tensor conv2d_forward(const Tensor& x, const Tensor& w, const Tensor* b, int stride, int padding) {
  const ConvGeom g = conv_geom(x, w, stride, padding);
  check_conv_args("conv2d", x, w, b, w.dim(0), stride, padding);
  const int64_t N = x.dim(0), O = w.dim(0), P = g.grid(), nb = forward_chunk_size(g, N);
  Tensor y = Tensor::uninitialized(Shape{N, O, g.ho, g.wo});
  if (use_direct(g, O)) {
    direct_conv_forward(x.data(), w.data(), g, N, O, y.data());
    if (b) add_channel_bias(y, *b);
    return y;
  }
  Storage rows(static_cast<size_t>(g.ck() * nb * P)),
      padded(static_cast<size_t>(padded_floats(g, nb)));
  Storage out(static_cast<size_t>(nb > 1 ? O * nb * P : 0));
  const ConstMap wm(w.data(), O, g.ck());
  for (int64_t n0 = 0; n0 < N; n0 += nb) {
    const int64_t cur = std::min(nb, N - n0);
    im2row(x.data() + n0 * g.image(), g, cur, padded.data(), rows.data());
    const auto patches = ConstMap(rows.data(), cur * P, g.ck()).transpose();
    if (cur == 1) {  // [O, P] is already this image's NCHW block
      gemm(Map(y.data() + n0 * O * P, O, P), wm, patches);
      continue;
    }
    gemm(Map(out.data(), O, cur * P), wm, patches);
    from_channel_major_add(out.data(), cur, O, P, y.data() + n0 * O * P, false);
  }
  if (b) add_channel_bias(y, *b);
  return y;
}

void conv2d_backward(const Tensor& x, const Tensor& w, const Tensor& gy, int stride, int padding,
                     Conv2dGrads grads) {
  const ConvGeom g = conv_geom(x, w, stride, padding);
  const int64_t N = x.dim(0), O = w.dim(0), P = g.grid(), nb = chunk_size(g, N);
  if (gy.shape() != Shape{N, O, g.ho, g.wo})
    throw_shape_error("conv2d backward", gy.shape(), {N, O, g.ho, g.wo}, "(grad, output) differ");
  if (grads.b) accumulate_channel_sum(gy, *grads.b);
  if (!grads.x && !grads.w) return;
  if (use_direct(g, O)) {
    if (grads.x) direct_conv_backward_input(gy.data(), w.data(), g, N, O, grads.x->data());
    if (grads.w) direct_conv_backward_weight(x.data(), gy.data(), g, N, O, grads.w->data());
    return;
  }
  Storage cols(static_cast<size_t>(g.ck() * nb * P)), gym(static_cast<size_t>(O * nb * P));
  Storage padded(static_cast<size_t>(grads.w ? padded_floats(g, nb) : 0));
  const ConstMap wm(w.data(), O, g.ck());
  for (int64_t n0 = 0; n0 < N; n0 += nb) {
    const int64_t cur = std::min(nb, N - n0);
    to_channel_major(gy.data() + n0 * O * P, cur, O, P, gym.data());
    const ConstMap gm(gym.data(), O, cur * P);
    if (grads.w) {  // the patch rows, in the column buffer before the input gradient's use
      im2row(x.data() + n0 * g.image(), g, cur, padded.data(), cols.data());
      gemm(Map(grads.w->data(), O, g.ck()), gm, ConstMap(cols.data(), cur * P, g.ck()), true);
    }
    if (grads.x) {
      gemm(Map(cols.data(), g.ck(), cur * P), wm.transpose(), gm);
      col2im_add(cols.data(), g, cur, grads.x->data() + n0 * g.image());
    }
  }
}

Tensor conv_transpose2d_forward(const Tensor& x, const Tensor& w, const Tensor* b, int stride,
                                int padding, int output_padding) {
  const ConvGeom g = conv_transpose_geom(x, w, stride, padding, output_padding);
  check_conv_args("conv_transpose2d", x, w, b, w.dim(1), stride, padding);
  const int64_t N = x.dim(0), Ci = x.dim(1), P = g.grid(), nb = chunk_size(g, N);
  const ConstMap wm(w.data(), Ci, g.ck());
  if (is_pointwise_expand(x, padding, output_padding)) {
    Tensor y = Tensor::uninitialized(Shape{N, g.c, g.h, g.w});
    gemm(Map(y.data(), N, g.ck()), ConstMap(x.data(), N, Ci), wm);
    if (b) add_channel_bias(y, *b);
    return y;
  }
  Tensor y(Shape{N, g.c, g.h, g.w}, 0.0f);
  if (use_direct(g, Ci)) {  // the input gradient of the conv this is the adjoint of
    direct_conv_backward_input(x.data(), w.data(), g, N, Ci, y.data());
    if (b) add_channel_bias(y, *b);
    return y;
  }
  Storage cols(static_cast<size_t>(g.ck() * nb * P)), xm(static_cast<size_t>(Ci * nb * P));
  for (int64_t n0 = 0; n0 < N; n0 += nb) {
    const int64_t cur = std::min(nb, N - n0);
    to_channel_major(x.data() + n0 * Ci * P, cur, Ci, P, xm.data());
    gemm(Map(cols.data(), g.ck(), cur * P), wm.transpose(), ConstMap(xm.data(), Ci, cur * P));
    col2im_add(cols.data(), g, cur, y.data() + n0 * g.image());
  }
  if (b) add_channel_bias(y, *b);
  return y;
}

void conv_transpose2d_backward(const Tensor& x, const Tensor& w, const Tensor& gy, int stride,
                               int padding, Conv2dGrads grads) {
  const int64_t N = x.dim(0), Ci = x.dim(1);
  // output_padding only adds rows/cols at the far edge; recover it from gy's shape.
  if (gy.rank() != 4) throw std::invalid_argument("conv_transpose2d backward: grad must be 4-D");
  const int output_padding = static_cast<int>(
      gy.dim(2) - conv_transpose_output_size(x.dim(2), w.dim(2), stride, padding, 0));
  const ConvGeom g = conv_transpose_geom(x, w, stride, padding, output_padding);
  if (gy.shape() != Shape{N, g.c, g.h, g.w})
    throw_shape_error("conv_transpose2d backward", gy.shape(), {N, g.c, g.h, g.w},
                      "(grad, output) differ");
  const int64_t P = g.grid(), nb = chunk_size(g, N);
  if (grads.b) accumulate_channel_sum(gy, *grads.b);
  if (!grads.x && !grads.w) return;
  const ConstMap wm(w.data(), Ci, g.ck());
  if (is_pointwise_expand(x, padding, output_padding)) {
    const ConstMap gm(gy.data(), N, g.ck());
    if (grads.x) gemm(Map(grads.x->data(), N, Ci), gm, wm.transpose(), true);
    if (grads.w)
      gemm(Map(grads.w->data(), Ci, g.ck()), ConstMap(x.data(), N, Ci).transpose(), gm, true);
    return;
  }
  if (use_direct(g, Ci)) {  // gx is the conv's forward of gy, gw the conv's weight gradient
    if (grads.x) direct_conv_forward(gy.data(), w.data(), g, N, Ci, grads.x->data(), true);
    if (grads.w) direct_conv_backward_weight(gy.data(), x.data(), g, N, Ci, grads.w->data());
    return;
  }
  Storage cols(static_cast<size_t>(g.ck() * nb * P)), xm(static_cast<size_t>(Ci * nb * P));
  for (int64_t n0 = 0; n0 < N; n0 += nb) {
    const int64_t cur = std::min(nb, N - n0);
    im2col(gy.data() + n0 * g.image(), g, cur, cols.data());
    const ConstMap cm(cols.data(), g.ck(), cur * P);
    if (grads.x) {
      gemm(Map(xm.data(), Ci, cur * P), wm, cm);
      from_channel_major_add(xm.data(), cur, Ci, P, grads.x->data() + n0 * Ci * P, true);
    }
    if (grads.w) {
      to_channel_major(x.data() + n0 * Ci * P, cur, Ci, P, xm.data());
      gemm(Map(grads.w->data(), Ci, g.ck()), ConstMap(xm.data(), Ci, cur * P), cm.transpose(),
           true);
    }
  }
}

}  // namespace gwrl::nn
