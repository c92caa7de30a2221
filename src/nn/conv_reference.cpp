// Direct-loop convolution references (every tap of the definition, no blocking): what the
// fast kernels of conv_kernels.cpp are tested against.
#include <cstdint>

#include "nn/conv_geom.h"
#include "nn/conv_kernels.h"

namespace gwrl::nn {

using namespace conv_detail;

namespace {
// Calls f(n, o, oh, ow, c, ki, kj, ih, iw) for every in-bounds tap of a convolution.
template <class F>
void for_each_tap(const ConvGeom& g, int64_t N, int64_t O, F f) {
  for (int64_t n = 0; n < N; ++n)
    for (int64_t o = 0; o < O; ++o)
      for (int64_t oh = 0; oh < g.ho; ++oh)
        for (int64_t ow = 0; ow < g.wo; ++ow)
          for (int64_t c = 0; c < g.c; ++c)
            for (int64_t ki = 0; ki < g.kh; ++ki)
              for (int64_t kj = 0; kj < g.kw; ++kj) {
                const int64_t ih = oh * g.s - g.p + ki, iw = ow * g.s - g.p + kj;
                if (ih >= 0 && ih < g.h && iw >= 0 && iw < g.w) f(n, o, oh, ow, c, ki, kj, ih, iw);
              }
}
}  // namespace

Tensor conv2d_reference(const Tensor& x, const Tensor& w, const Tensor* b, int stride,
                        int padding) {
  const ConvGeom g = conv_geom(x, w, stride, padding);
  const int64_t N = x.dim(0), O = w.dim(0);
  Tensor y(Shape{N, O, g.ho, g.wo}, 0.0f);
  for_each_tap(g, N, O,
               [&](int64_t n, int64_t o, int64_t oh, int64_t ow, int64_t c, int64_t ki, int64_t kj,
                   int64_t ih, int64_t iw) {
                 y[((n * O + o) * g.ho + oh) * g.wo + ow] +=
                     x[((n * g.c + c) * g.h + ih) * g.w + iw] *
                     w[((o * g.c + c) * g.kh + ki) * g.kw + kj];
               });
  if (b) add_channel_bias(y, *b);
  return y;
}

void conv2d_backward_reference(const Tensor& x, const Tensor& w, const Tensor& gy, int stride,
                               int padding, Conv2dGrads grads) {
  const ConvGeom g = conv_geom(x, w, stride, padding);
  const int64_t N = x.dim(0), O = w.dim(0);
  for_each_tap(g, N, O,
               [&](int64_t n, int64_t o, int64_t oh, int64_t ow, int64_t c, int64_t ki, int64_t kj,
                   int64_t ih, int64_t iw) {
                 const float gv = gy[((n * O + o) * g.ho + oh) * g.wo + ow];
                 const int64_t xi = ((n * g.c + c) * g.h + ih) * g.w + iw,
                               wi = ((o * g.c + c) * g.kh + ki) * g.kw + kj;
                 if (grads.x) (*grads.x)[xi] += gv * w[wi];
                 if (grads.w) (*grads.w)[wi] += gv * x[xi];
               });
  if (grads.b) accumulate_channel_sum(gy, *grads.b);
}

Tensor conv_transpose2d_reference(const Tensor& x, const Tensor& w, const Tensor* b, int stride,
                                  int padding, int output_padding) {
  const ConvGeom g = conv_transpose_geom(x, w, stride, padding, output_padding);
  const int64_t N = x.dim(0), Ci = x.dim(1), Co = g.c;
  Tensor y(Shape{N, Co, g.h, g.w}, 0.0f);
  // Scatter form: input pixel (ih, iw) of channel ci feeds output (ih*s - p + ki, iw*s - p + kj).
  for (int64_t n = 0; n < N; ++n)
    for (int64_t ci = 0; ci < Ci; ++ci)
      for (int64_t ih = 0; ih < x.dim(2); ++ih)
        for (int64_t iw = 0; iw < x.dim(3); ++iw)
          for (int64_t co = 0; co < Co; ++co)
            for (int64_t ki = 0; ki < g.kh; ++ki)
              for (int64_t kj = 0; kj < g.kw; ++kj) {
                const int64_t oh = ih * stride - padding + ki, ow = iw * stride - padding + kj;
                if (oh < 0 || oh >= g.h || ow < 0 || ow >= g.w) continue;
                y[((n * Co + co) * g.h + oh) * g.w + ow] +=
                    x[((n * Ci + ci) * x.dim(2) + ih) * x.dim(3) + iw] *
                    w[((ci * Co + co) * g.kh + ki) * g.kw + kj];
              }
  if (b) add_channel_bias(y, *b);
  return y;
}

void conv_transpose2d_backward_reference(const Tensor& x, const Tensor& w, const Tensor& gy,
                                         int stride, int padding, Conv2dGrads grads) {
  const int64_t N = x.dim(0), Ci = x.dim(1), Co = w.dim(1), kh = w.dim(2), kw = w.dim(3);
  const int64_t H = x.dim(2), W = x.dim(3), Ho = gy.dim(2), Wo = gy.dim(3);
  for (int64_t n = 0; n < N; ++n)
    for (int64_t ci = 0; ci < Ci; ++ci)
      for (int64_t ih = 0; ih < H; ++ih)
        for (int64_t iw = 0; iw < W; ++iw)
          for (int64_t co = 0; co < Co; ++co)
            for (int64_t ki = 0; ki < kh; ++ki)
              for (int64_t kj = 0; kj < kw; ++kj) {
                const int64_t oh = ih * stride - padding + ki, ow = iw * stride - padding + kj;
                if (oh < 0 || oh >= Ho || ow < 0 || ow >= Wo) continue;
                const float gv = gy[((n * Co + co) * Ho + oh) * Wo + ow];
                const int64_t xi = ((n * Ci + ci) * H + ih) * W + iw,
                              wi = ((ci * Co + co) * kh + ki) * kw + kj;
                if (grads.x) (*grads.x)[xi] += gv * w[wi];
                if (grads.w) (*grads.w)[wi] += gv * x[xi];
              }
  if (grads.b) accumulate_channel_sum(gy, *grads.b);
}

}  // namespace gwrl::nn
