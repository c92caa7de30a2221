// Direct (no patch matrix) convolution kernels, see conv_direct.h. The polyphase form:
// phase plane (a, b) of channel c holds the zero-padded input at rows s*i + a - p and
// columns s*j + b - p, and kernel tap (s*ki + a, s*kj + b) becomes tap (ki, kj) of a
// ceil(k/s)-sized kernel on that plane; then every layer is a stride-1 correlation
// (corr_forward) or its weight gradient (corr_weight_grad). The input gradient is the
// forward kernel on the zero-padded output gradient with the flipped, transposed kernel.
// Vectors are nn/simd.h's 16 floats: AVX-512 under -march=native, lowered to narrower
// instructions elsewhere (GWRL_NATIVE=OFF).
#pragma GCC diagnostic ignored "-Wpsabi"

#include "nn/conv_direct.h"

#include <algorithm>
#include <cstring>
#include <type_traits>
#include <vector>

#include "nn/simd.h"
#include "nn/threads.h"

namespace gwrl::nn::conv_detail {
namespace {

using simd::kLanes;
using simd::lane_sum;
using simd::load;
using simd::Vec;

inline void store(float* p, const Vec& v, int64_t lanes) {
  if (lanes == kLanes)
    std::memcpy(p, &v, sizeof(Vec));
  else
    std::memcpy(p, &v, size_t(lanes) * sizeof(float));
}

int64_t round_up(int64_t v, int64_t m) { return (v + m - 1) / m * m; }
int64_t ceil_div(int64_t a, int64_t b) { return (a + b - 1) / b; }

// A stack of planes: [count][rows][pitch] floats, with a vector of slack at the end so the
// last tile of the last row may read past the plane.
struct Planes {
  int64_t count = 0, rows = 0, pitch = 0;
  std::vector<float> data;
  void resize(int64_t c, int64_t r, int64_t p) {
    count = c, rows = r, pitch = p;
    data.assign(size_t(c * r * p + 2 * kLanes), 0.0f);
  }
  int64_t plane() const { return rows * pitch; }
  float* at(int64_t c, int64_t r) { return data.data() + c * plane() + r * pitch; }
  const float* at(int64_t c, int64_t r) const { return data.data() + c * plane() + r * pitch; }
};

// The polyphase shape of a geometry: s*s planes per channel, ceil(k/s) kernel taps.
struct Phases {
  int64_t s, kh, kw;  // s, and the phase kernel's size
  int64_t count() const { return s * s; }
};
Phases phases_of(const ConvGeom& g) { return {g.s, ceil_div(g.kh, g.s), ceil_div(g.kw, g.s)}; }

// out[o][i][j] (+)= sum_{c, ki, kj} wp[c][ki][kj][o] * in[c][i + ki][j + kj] for o < OB,
// i < rows, j in [j0, j1) (and < cols), TW vectors of columns per step. wp is packed with
// kOutBlock weights per tap, so one tap's weights of a block are adjacent.
constexpr int64_t kOutBlock = 8;

template <int OB, int TW>
void corr_tile_rows(const float* in, int64_t cin, int64_t in_plane, int64_t in_pitch,
                    const float* wp, int64_t kh, int64_t kw, float* out, int64_t out_plane,
                    int64_t out_pitch, int64_t rows, int64_t cols, int64_t j0, int64_t j1,
                    bool accumulate) {
  for (int64_t i = 0; i < rows; ++i)
    for (int64_t j = j0; j < j1; j += TW * kLanes) {
      Vec acc[OB][TW] = {};
      const float* w = wp;
      for (int64_t c = 0; c < cin; ++c)
        for (int64_t ki = 0; ki < kh; ++ki) {
          const float* row = in + c * in_plane + (i + ki) * in_pitch + j;
          for (int64_t kj = 0; kj < kw; ++kj, w += kOutBlock) {
            Vec x[TW];
            for (int t = 0; t < TW; ++t) x[t] = load(row + kj + t * kLanes);
            for (int o = 0; o < OB; ++o)
              for (int t = 0; t < TW; ++t) acc[o][t] += w[o] * x[t];
          }
        }
      for (int o = 0; o < OB; ++o)
        for (int t = 0; t < TW; ++t) {
          const int64_t col = j + t * kLanes;
          if (col >= cols) continue;
          const int64_t lanes = std::min(kLanes, cols - col);
          float* dst = out + o * out_plane + i * out_pitch + col;
          if (accumulate) {
            Vec old = {};
            std::memcpy(&old, dst, size_t(lanes) * sizeof(float));
            acc[o][t] = old + acc[o][t];
          }
          store(dst, acc[o][t], lanes);
        }
    }
}

template <int OB>
void corr_block(const float* in, int64_t cin, int64_t in_plane, int64_t in_pitch, const float* wp,
                int64_t kh, int64_t kw, float* out, int64_t out_plane, int64_t out_pitch,
                int64_t rows, int64_t cols, bool accumulate) {
  const int64_t wide = cols / (2 * kLanes) * (2 * kLanes);
  corr_tile_rows<OB, 2>(in, cin, in_plane, in_pitch, wp, kh, kw, out, out_plane, out_pitch, rows,
                        cols, 0, wide, accumulate);
  if (wide < cols)
    corr_tile_rows<OB, 1>(in, cin, in_plane, in_pitch, wp, kh, kw, out, out_plane, out_pitch, rows,
                          cols, wide, cols, accumulate);
}

// Packs weight(o, c, ki, kj) for o < O into blocks of kOutBlock outputs,
// [block][c][ki][kj][kOutBlock], zero past O.
template <class W>
std::vector<float> pack_blocks(int64_t O, int64_t cin, int64_t kh, int64_t kw, W weight) {
  const int64_t blocks = ceil_div(O, kOutBlock), taps = cin * kh * kw;
  std::vector<float> packed(size_t(blocks * taps * kOutBlock), 0.0f);
  for (int64_t o = 0; o < O; ++o)
    for (int64_t c = 0; c < cin; ++c)
      for (int64_t ki = 0; ki < kh; ++ki)
        for (int64_t kj = 0; kj < kw; ++kj) {
          const int64_t t = (c * kh + ki) * kw + kj;
          packed[size_t(((o / kOutBlock) * taps + t) * kOutBlock + o % kOutBlock)] =
              weight(o, c, ki, kj);
        }
  return packed;
}

// out[o] (+)= the stride-1 correlation of `in` (from row row0, column col0 on) with the
// packed weights, for O output planes of rows x cols.
void corr_forward(const Planes& in, int64_t row0, int64_t col0, const std::vector<float>& packed,
                  int64_t O, int64_t kh, int64_t kw, float* out, int64_t out_plane,
                  int64_t out_pitch, int64_t rows, int64_t cols, bool accumulate) {
  const float* base = in.data.data() + row0 * in.pitch + col0;
  const int64_t taps = in.count * kh * kw;
  for (int64_t o0 = 0; o0 < O; o0 += kOutBlock) {
    const float* wp = packed.data() + (o0 / kOutBlock) * taps * kOutBlock;
    float* dst = out + o0 * out_plane;
    auto run = [&](auto ob) {
      corr_block<decltype(ob)::value>(base, in.count, in.plane(), in.pitch, wp, kh, kw, dst,
                                      out_plane, out_pitch, rows, cols, accumulate);
    };
    switch (std::min(kOutBlock, O - o0)) {
      case 1:
        run(std::integral_constant<int, 1>{});
        break;
      case 2:
        run(std::integral_constant<int, 2>{});
        break;
      case 3:
        run(std::integral_constant<int, 3>{});
        break;
      case 4:
        run(std::integral_constant<int, 4>{});
        break;
      case 5:
        run(std::integral_constant<int, 5>{});
        break;
      case 6:
        run(std::integral_constant<int, 6>{});
        break;
      case 7:
        run(std::integral_constant<int, 7>{});
        break;
      default:
        run(std::integral_constant<int, 8>{});
        break;
    }
  }
}

// G[o][c][ki][kj] += sum_{i < rows, j < wt} dy[o][i][j] * in[c][i + ki][j + kj] for o < OB;
// wt is a multiple of kLanes and dy is zero in columns it does not have.
template <int OB, int KW>
void wgrad_block(const float* dy, int64_t dy_plane, int64_t dy_pitch, const Planes& in, int64_t kh,
                 int64_t rows, int64_t wt, float* G, int64_t g_plane) {
  for (int64_t c = 0; c < in.count; ++c)
    for (int64_t ki = 0; ki < kh; ++ki) {
      Vec acc[OB][KW] = {};
      for (int64_t i = 0; i < rows; ++i) {
        const float* xr = in.at(c, i + ki);
        const float* dr = dy + i * dy_pitch;
        for (int64_t j = 0; j < wt; j += kLanes) {
          Vec d[OB];
          for (int o = 0; o < OB; ++o) d[o] = load(dr + o * dy_plane + j);
          for (int kj = 0; kj < KW; ++kj) {
            const Vec x = load(xr + j + kj);
            for (int o = 0; o < OB; ++o) acc[o][kj] += d[o] * x;
          }
        }
      }
      for (int o = 0; o < OB; ++o)
        for (int kj = 0; kj < KW; ++kj)
          G[o * g_plane + (c * kh + ki) * KW + kj] += lane_sum(acc[o][kj]);
    }
}

constexpr int64_t kGradBlock = 4;
constexpr int64_t kMaxPhaseKernel = 5;

template <int KW>
void wgrad_all(const float* dy, int64_t O, int64_t dy_plane, int64_t dy_pitch, const Planes& in,
               int64_t kh, int64_t rows, int64_t wt, float* G) {
  const int64_t g_plane = in.count * kh * KW;
  for (int64_t o0 = 0; o0 < O; o0 += kGradBlock) {
    const float* d = dy + o0 * dy_plane;
    float* g = G + o0 * g_plane;
    switch (std::min(kGradBlock, O - o0)) {
      case 1:
        wgrad_block<1, KW>(d, dy_plane, dy_pitch, in, kh, rows, wt, g, g_plane);
        break;
      case 2:
        wgrad_block<2, KW>(d, dy_plane, dy_pitch, in, kh, rows, wt, g, g_plane);
        break;
      case 3:
        wgrad_block<3, KW>(d, dy_plane, dy_pitch, in, kh, rows, wt, g, g_plane);
        break;
      default:
        wgrad_block<4, KW>(d, dy_plane, dy_pitch, in, kh, rows, wt, g, g_plane);
        break;
    }
  }
}

void wgrad(const float* dy, int64_t O, int64_t dy_plane, int64_t dy_pitch, const Planes& in,
           int64_t kh, int64_t kw, int64_t rows, int64_t wt, float* G) {
  switch (kw) {
    case 1:
      wgrad_all<1>(dy, O, dy_plane, dy_pitch, in, kh, rows, wt, G);
      break;
    case 2:
      wgrad_all<2>(dy, O, dy_plane, dy_pitch, in, kh, rows, wt, G);
      break;
    case 3:
      wgrad_all<3>(dy, O, dy_plane, dy_pitch, in, kh, rows, wt, G);
      break;
    case 4:
      wgrad_all<4>(dy, O, dy_plane, dy_pitch, in, kh, rows, wt, G);
      break;
    default:
      wgrad_all<5>(dy, O, dy_plane, dy_pitch, in, kh, rows, wt, G);
      break;
  }
}

// row[j] = from[2 * j] for j in [lo, hi): a constant stride, which the compiler turns into
// vector loads and permutes.
void gather_stride2(const float* from, int64_t lo, int64_t hi, float* row) {
  for (int64_t j = lo; j < hi; ++j) row[j] = from[2 * j];
}

// Phase plane q = a*s + b of channel c is plane q*C + c (phase-major, so one phase's
// channels are adjacent): in[q*C + c][i][j] = x[c][s*i + a - p][s*j + b - p], zero outside.
void fill_phases(const float* x, const ConvGeom& g, Planes& in) {
  const int64_t s = g.s;
  for (int64_t q = 0; q < s * s; ++q)
    for (int64_t c = 0; c < g.c; ++c) {
      const int64_t a = q / s, b = q % s;
      const float* plane = x + c * g.h * g.w;
      for (int64_t i = 0; i < in.rows; ++i) {
        float* row = in.at(q * g.c + c, i);
        const int64_t ih = s * i + a - g.p;
        if (ih < 0 || ih >= g.h) {
          std::fill(row, row + in.pitch, 0.0f);
          continue;
        }
        const float* src = plane + ih * g.w;
        // Columns j with 0 <= s*j + b - p < w.
        const int64_t lo = std::min(in.pitch, g.p - b <= 0 ? int64_t{0} : ceil_div(g.p - b, s));
        const int64_t hi = std::clamp<int64_t>(
            g.w - 1 + g.p - b < 0 ? 0 : (g.w - 1 + g.p - b) / s + 1, lo, in.pitch);
        std::fill(row, row + lo, 0.0f);
        const float* from = src + b - g.p;  // row[j] = from[s * j]
        if (s == 1)
          std::memcpy(row + lo, from + lo, size_t(hi - lo) * sizeof(float));
        else if (s == 2)
          gather_stride2(from, lo, hi, row);
        else
          for (int64_t j = lo; j < hi; ++j) row[j] = from[s * j];
        std::fill(row + hi, row + in.pitch, 0.0f);
      }
    }
}

// The phase kernel: tap (ki, kj) of plane q*C + c for output o.
struct PhaseKernel {
  const float* w;
  const ConvGeom& g;
  float operator()(int64_t o, int64_t qc, int64_t ki, int64_t kj) const {
    const int64_t q = qc / g.c, c = qc % g.c, a = q / g.s, b = q % g.s;
    const int64_t ri = g.s * ki + a, rj = g.s * kj + b;
    return ri < g.kh && rj < g.kw ? w[((o * g.c + c) * g.kh + ri) * g.kw + rj] : 0.0f;
  }
};

}  // namespace

bool direct_conv_supported(const ConvGeom& g) {
  return ceil_div(g.kw, g.s) <= kMaxPhaseKernel && ceil_div(g.kh, g.s) <= kMaxPhaseKernel;
}

// Measured per layer (gwrl bench nn --only gemm,vae_factory_layers): the direct kernels win
// or tie wherever a grid row fills a vector, up to 32 x 64 channels (the width-128 Factory
// encoder's second and third convs); on 8x8 grids, and with more channels, the GEMM wins.
bool direct_conv_preferred(const ConvGeom& g, int64_t O) {
  return direct_conv_supported(g) && g.wo >= kLanes && O * g.c <= 4096;
}

void direct_conv_forward(const float* x, const float* w, const ConvGeom& g, int64_t N, int64_t O,
                         float* y, bool accumulate) {
  const Phases ph = phases_of(g);
  const int64_t cp = g.c * ph.count(), P = g.grid();
  const std::vector<float> packed = pack_blocks(O, cp, ph.kh, ph.kw, PhaseKernel{w, g});
  const int64_t rows = g.ho + ph.kh - 1, pitch = round_up(g.wo, kLanes) + ph.kw - 1;
  parallel_chunks(N, 1, [&](int64_t nb, int64_t ne) {
    Planes in;
    in.resize(cp, rows, pitch);
    for (int64_t n = nb; n < ne; ++n) {
      fill_phases(x + n * g.image(), g, in);
      corr_forward(in, 0, 0, packed, O, ph.kh, ph.kw, y + n * O * P, P, g.wo, g.ho, g.wo,
                   accumulate);
    }
  });
}

void direct_conv_backward_input(const float* gy, const float* w, const ConvGeom& g, int64_t N,
                                int64_t O, float* gx) {
  const Phases ph = phases_of(g);
  const int64_t s = g.s, P = g.grid();
  // Per phase q, the flipped, transposed phase kernel: outputs c, inputs o.
  std::vector<std::vector<float>> packed(size_t(ph.count()));
  const PhaseKernel kernel{w, g};
  for (int64_t q = 0; q < ph.count(); ++q)
    packed[size_t(q)] =
        pack_blocks(g.c, O, ph.kh, ph.kw, [&](int64_t c, int64_t o, int64_t a, int64_t b) {
          return kernel(o, q * g.c + c, ph.kh - 1 - a, ph.kw - 1 - b);
        });
  // gy zero-padded by kernel - 1 before, enough after for the last tile's reads.
  const int64_t gy_rows = g.ho + 2 * (ph.kh - 1) + 1;
  const int64_t gy_pitch = round_up(g.wo + ph.kw - 1, kLanes) + ph.kw + ceil_div(g.p, s) + 1;
  parallel_chunks(N, 1, [&](int64_t nb, int64_t ne) {
    Planes padded, out;
    padded.resize(O, gy_rows, gy_pitch);
    for (int64_t n = nb; n < ne; ++n) {
      for (int64_t o = 0; o < O; ++o)
        for (int64_t i = 0; i < g.ho; ++i)
          std::memcpy(padded.at(o, i + ph.kh - 1) + ph.kw - 1, gy + (n * O + o) * P + i * g.wo,
                      size_t(g.wo) * sizeof(float));
      float* gxn = gx + n * g.image();
      for (int64_t q = 0; q < ph.count(); ++q) {
        const int64_t a = q / s, b = q % s;
        // Phase rows i with 0 <= s*i + a - p < h (and i < ho + kh - 1), likewise columns.
        const int64_t i0 = g.p - a <= 0 ? 0 : ceil_div(g.p - a, s),
                      j0 = g.p - b <= 0 ? 0 : ceil_div(g.p - b, s);
        const int64_t i1 =
            std::min(g.ho + ph.kh - 1, g.h - 1 + g.p - a < 0 ? 0 : (g.h - 1 + g.p - a) / s + 1);
        const int64_t j1 =
            std::min(g.wo + ph.kw - 1, g.w - 1 + g.p - b < 0 ? 0 : (g.w - 1 + g.p - b) / s + 1);
        if (i1 <= i0 || j1 <= j0) continue;
        const int64_t rows = i1 - i0, cols = j1 - j0;
        if (out.count != g.c || out.rows < rows || out.pitch < cols) out.resize(g.c, rows, cols);
        corr_forward(padded, i0, j0, packed[size_t(q)], g.c, ph.kh, ph.kw, out.data.data(),
                     out.plane(), out.pitch, rows, cols, false);
        for (int64_t c = 0; c < g.c; ++c)
          for (int64_t i = 0; i < rows; ++i) {
            const float* src = out.at(c, i);
            float* dst = gxn + (c * g.h + s * (i0 + i) + a - g.p) * g.w + s * j0 + b - g.p;
            if (s == 1)
              for (int64_t j = 0; j < cols; ++j) dst[j] += src[j];
            else
              for (int64_t j = 0; j < cols; ++j) dst[s * j] += src[j];
          }
      }
    }
  });
}

void direct_conv_backward_weight(const float* x, const float* gy, const ConvGeom& g, int64_t N,
                                 int64_t O, float* gw) {
  const Phases ph = phases_of(g);
  const int64_t cp = g.c * ph.count(), P = g.grid(), wt = round_up(g.wo, kLanes);
  const int64_t rows = g.ho + ph.kh - 1, pitch = wt + ph.kw - 1, per = O * cp * ph.kh * ph.kw;
  const bool copy_gy = wt != g.wo;  // the kernel needs zeros past each row
  // Fixed pieces of the batch (not one per thread), summed in order below.
  const int64_t pieces = std::min<int64_t>(N, 6);
  std::vector<float> partial(size_t(pieces * per), 0.0f);
  parallel_chunks(pieces, 1, [&](int64_t pb, int64_t pe) {
    Planes in, dy;
    in.resize(cp, rows, pitch);
    if (copy_gy) dy.resize(O, g.ho, wt);
    for (int64_t piece = pb; piece < pe; ++piece)
      for (int64_t n = N * piece / pieces; n < N * (piece + 1) / pieces; ++n) {
        fill_phases(x + n * g.image(), g, in);
        const float* d = gy + n * O * P;
        if (copy_gy) {
          for (int64_t o = 0; o < O; ++o)
            for (int64_t i = 0; i < g.ho; ++i)
              std::memcpy(dy.at(o, i), d + o * P + i * g.wo, size_t(g.wo) * sizeof(float));
          d = dy.data.data();
        }
        wgrad(d, O, copy_gy ? dy.plane() : P, copy_gy ? dy.pitch : g.wo, in, ph.kh, ph.kw, g.ho, wt,
              partial.data() + piece * per);
      }
  });
  for (int64_t o = 0; o < O; ++o)
    for (int64_t qc = 0; qc < cp; ++qc)
      for (int64_t ki = 0; ki < ph.kh; ++ki)
        for (int64_t kj = 0; kj < ph.kw; ++kj) {
          const int64_t q = qc / g.c, c = qc % g.c, ri = g.s * ki + q / g.s,
                        rj = g.s * kj + q % g.s;
          if (ri >= g.kh || rj >= g.kw) continue;
          const int64_t idx = ((o * cp + qc) * ph.kh + ki) * ph.kw + kj;
          float sum = 0.0f;
          for (int64_t piece = 0; piece < pieces; ++piece)
            sum += partial[size_t(piece * per + idx)];
          gw[((o * g.c + c) * g.kh + ri) * g.kw + rj] += sum;
        }
}

}  // namespace gwrl::nn::conv_detail
