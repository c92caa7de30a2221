// The triangle rasteriser: each triangle is culled, clipped against the near plane,
// projected, then filled row by row over the exact span its three edge functions allow,
// interpolating 1/z, u/z, v/z linearly in screen space (perspective-correct texturing).
#include "envs/raster_renderer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#if defined(__AVX512F__)
#include <immintrin.h>
// GCC 12 warns about the deliberately undefined registers inside its own AVX-512 intrinsics
// (GCC bug 105593).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace gwrl::envs {

Vec3 normalized(Vec3 a) {
  const float n = std::sqrt(dot(a, a));
  return n > 0 ? (1.0f / n) * a : a;
}

uint32_t pack_rgb(float r, float g, float b) {
  auto q = [](float c) { return uint32_t(std::lround(std::clamp(c, 0.0f, 1.0f) * 255.0f)); };
  return q(r) | (q(g) << 8) | (q(b) << 16);
}

RasterTexture::RasterTexture(int log2_w, int log2_h)
    : log2_width(log2_w), log2_height(log2_h), texels(size_t(1) << (log2_w + log2_h), 0) {
  if (log2_w < 0 || log2_h < 0 || log2_w > 10 || log2_h > 10)
    throw std::invalid_argument("RasterTexture: sides must be 1..1024 texels");
}

void RasterTexture::set(int x, int y, float r, float g, float b) {
  texels[(size_t(y) << log2_width) + x] = pack_rgb(r, g, b);
}

RasterCamera RasterCamera::look(Vec3 position, float yaw, float pitch_down, float hfov, int size) {
  RasterCamera c;
  c.position = position;
  const float cp = std::cos(pitch_down), sp = std::sin(pitch_down);
  c.forward = {std::cos(yaw) * cp, std::sin(yaw) * cp, -sp};
  c.right = {std::sin(yaw), -std::cos(yaw), 0.0f};
  c.up = cross(c.right, c.forward);
  c.focal = 0.5f * float(size) / std::tan(0.5f * hfov);
  c.size = size;
  return c;
}

Vec3 RasterCamera::to_camera(Vec3 p) const {
  const Vec3 d = p - position;
  return {dot(d, right), dot(d, up), dot(d, forward)};
}

RasterRenderer::RasterRenderer(int size, int samples)
    : size_(size), samples_(samples), n_(size * samples) {
  if (size <= 0 || samples <= 0 || samples > 4)
    throw std::invalid_argument("RasterRenderer: size must be positive and samples 1..4");
  colour_.assign(size_t(n_) * n_, 0);
  depth_.assign(size_t(n_) * n_, 0.0f);
  object_.assign(size_t(n_) * n_, 0);
}

void RasterRenderer::clear(uint32_t background) {
  std::fill(colour_.begin(), colour_.end(), background | 0xFF000000u);
  std::fill(depth_.begin(), depth_.end(), 0.0f);
  std::fill(object_.begin(), object_.end(), uint8_t(0));
}

void RasterRenderer::draw(const RasterCamera& camera, std::span<const RasterTriangle> triangles,
                          std::span<const RasterTexture> textures) {
  if (camera.size != n_) throw std::invalid_argument("RasterRenderer::draw: camera size mismatch");
  for (const RasterTriangle& t : triangles) {
    const Vec3 normal = cross(t.p[1] - t.p[0], t.p[2] - t.p[0]);
    if (dot(normal, camera.position - t.p[0]) <= 0.0f) continue;  // back face
    if (t.texture < 0 || size_t(t.texture) >= textures.size())
      throw std::out_of_range("RasterRenderer::draw: texture " + std::to_string(t.texture) +
                              " of " + std::to_string(textures.size()));
    draw_clipped(camera, t, textures[size_t(t.texture)]);
  }
}

void RasterRenderer::draw_clipped(const RasterCamera& camera, const RasterTriangle& t,
                                  const RasterTexture& texture) {
  struct CamVertex {
    Vec3 c;
    float u, v;
  };
  CamVertex in[3];
  int behind = 0;
  for (int i = 0; i < 3; ++i) {
    in[i] = {camera.to_camera(t.p[i]), t.u[i], t.v[i]};
    behind += in[i].c.z < kNear;
  }
  if (behind == 3) return;
  // Sutherland-Hodgman against z = kNear: a triangle becomes at most a quad.
  CamVertex poly[4];
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const CamVertex& a = in[i];
    const CamVertex& b = in[(i + 1) % 3];
    const bool a_in = a.c.z >= kNear, b_in = b.c.z >= kNear;
    if (a_in) poly[n++] = a;
    if (a_in != b_in) {
      const float s = (kNear - a.c.z) / (b.c.z - a.c.z);
      poly[n++] = {a.c + s * (b.c - a.c), a.u + s * (b.u - a.u), a.v + s * (b.v - a.v)};
    }
  }
  const float half = 0.5f * float(n_);
  ScreenVertex sv[4];
  for (int i = 0; i < n; ++i) {
    const float iz = 1.0f / poly[i].c.z;
    sv[i] = {half + camera.focal * poly[i].c.x * iz, half - camera.focal * poly[i].c.y * iz, iz,
             poly[i].u * iz, poly[i].v * iz};
  }
  const uint32_t light_bits = uint32_t(t.light) << 24;
  for (int i = 1; i + 1 < n; ++i) raster(sv[0], sv[i], sv[i + 1], texture, light_bits, t.object);
}

namespace {

// Offsetting before truncation makes int() a floor for coordinates down to -1024.
constexpr float kWrapOffset = 1024.0f;

// Depth-tests and shades `len` consecutive samples of one row; attributes are linear in the
// sample index i: iz0 + diz i, and so on.
void fill_span(int len, float iz0, float uz0, float vz0, float diz, float duz, float dvz,
               const RasterTexture& texture, uint32_t light_bits, uint8_t object,
               float* __restrict depth, uint32_t* __restrict colour, uint8_t* __restrict ids) {
  const uint32_t* tex = texture.texels.data();
  const int lw = texture.log2_width;
  const int wmask = texture.width() - 1, hmask = texture.height() - 1;
  int i = 0;
#if defined(__AVX512F__) && defined(__AVX512BW__) && defined(__AVX512VL__)
  const __m512 lane = _mm512_setr_ps(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512 v_iz0 = _mm512_set1_ps(iz0), v_diz = _mm512_set1_ps(diz);
  const __m512 v_uz0 = _mm512_set1_ps(uz0), v_duz = _mm512_set1_ps(duz);
  const __m512 v_vz0 = _mm512_set1_ps(vz0), v_dvz = _mm512_set1_ps(dvz);
  const __m512 offset = _mm512_set1_ps(kWrapOffset);
  const __m512i v_wmask = _mm512_set1_epi32(wmask), v_hmask = _mm512_set1_epi32(hmask);
  const __m128i shift = _mm_cvtsi32_si128(lw);
  const __m512i v_light = _mm512_set1_epi32(int(light_bits));
  const __m128i v_object = _mm_set1_epi8(char(object));
  for (; i < len; i += 16) {
    const int left = len - i;
    __mmask16 m = left >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << left) - 1);
    const __m512 fi = _mm512_add_ps(_mm512_set1_ps(float(i)), lane);
    const __m512 iz = _mm512_fmadd_ps(v_diz, fi, v_iz0);
    m = _mm512_mask_cmp_ps_mask(m, iz, _mm512_maskz_loadu_ps(m, depth + i), _CMP_GT_OQ);
    if (!m) continue;
    const __m512 z = _mm512_div_ps(_mm512_set1_ps(1.0f), iz);
    const __m512 u = _mm512_fmadd_ps(_mm512_fmadd_ps(v_duz, fi, v_uz0), z, offset);
    const __m512 v = _mm512_fmadd_ps(_mm512_fmadd_ps(v_dvz, fi, v_vz0), z, offset);
    const __m512i tu = _mm512_and_si512(_mm512_cvttps_epi32(u), v_wmask);
    const __m512i tv = _mm512_and_si512(_mm512_cvttps_epi32(v), v_hmask);
    const __m512i idx = _mm512_or_si512(_mm512_sll_epi32(tv, shift), tu);
    const __m512i texel = _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), m, idx, tex, 4);
    _mm512_mask_storeu_ps(depth + i, m, iz);
    _mm512_mask_storeu_epi32(colour + i, m, _mm512_or_si512(texel, v_light));
    _mm_mask_storeu_epi8(ids + i, m, v_object);
  }
#endif
  for (; i < len; ++i) {
    const float fi = float(i);
    const float iz = iz0 + diz * fi;
    if (iz > depth[i]) {
      const float z = 1.0f / iz;
      const int tu = int((uz0 + duz * fi) * z + kWrapOffset) & wmask;
      const int tv = int((vz0 + dvz * fi) * z + kWrapOffset) & hmask;
      depth[i] = iz;
      colour[i] = tex[(tv << lw) | tu] | light_bits;
      ids[i] = object;
    }
  }
}

}  // namespace

void RasterRenderer::raster(const ScreenVertex& a, const ScreenVertex& b0, const ScreenVertex& c0,
                            const RasterTexture& texture, uint32_t light_bits, uint8_t object) {
  // Setup in double: clipped triangles can reach far outside the screen.
  double area =
      (double(b0.x) - a.x) * (double(c0.y) - a.y) - (double(c0.x) - a.x) * (double(b0.y) - a.y);
  const ScreenVertex* b = &b0;
  const ScreenVertex* c = &c0;
  if (area < 0) {
    std::swap(b, c);
    area = -area;
  }
  if (area < 1e-9) return;
  const double ax = a.x, ay = a.y, bx = b->x, by = b->y, cx = c->x, cy = c->y;
  const double min_y = std::min({ay, by, cy}), max_y = std::max({ay, by, cy});
  const double min_x = std::min({ax, bx, cx}), max_x = std::max({ax, bx, cx});
  const int y0 = std::max(0, int(std::ceil(min_y - 0.5)));
  const int y1 = std::min(n_ - 1, int(std::floor(max_y - 0.5)));
  const int bx0 = std::max(0, int(std::ceil(min_x - 0.5)));
  const int bx1 = std::min(n_ - 1, int(std::floor(max_x - 0.5)));
  if (y0 > y1 || bx0 > bx1) return;

  // Edge functions E(x, y) = A x + B y + C >= 0 inside, for edges a->b, b->c, c->a.
  const double ex[3][2] = {{ax, ay}, {bx, by}, {cx, cy}};
  double A[3], B[3], C[3];
  for (int i = 0; i < 3; ++i) {
    const double* p = ex[i];
    const double* q = ex[(i + 1) % 3];
    A[i] = -(q[1] - p[1]);
    B[i] = q[0] - p[0];
    C[i] = (q[1] - p[1]) * p[0] - (q[0] - p[0]) * p[1];
  }
  // Attribute planes f(x, y) = f(a) + dfdx (x - ax) + dfdy (y - ay) (Cramer's rule).
  auto plane = [&](float fa, float fb, float fc, double& dfdx, double& dfdy) {
    dfdx = ((double(fb) - fa) * (cy - ay) - (double(fc) - fa) * (by - ay)) / area;
    dfdy = ((double(fc) - fa) * (bx - ax) - (double(fb) - fa) * (cx - ax)) / area;
  };
  double diz_dx, diz_dy, duz_dx, duz_dy, dvz_dx, dvz_dy;
  plane(a.iz, b->iz, c->iz, diz_dx, diz_dy);
  plane(a.uz, b->uz, c->uz, duz_dx, duz_dy);
  plane(a.vz, b->vz, c->vz, dvz_dx, dvz_dy);

  constexpr double kEps = 1e-7;
  // Each edge bounds the span on one side: x >= (or <=) slope * y + offset; a horizontal
  // edge either admits the whole row or none of it.
  double lo_slope[3], lo_offset[3], hi_slope[3], hi_offset[3], flat_b[3], flat_c[3];
  int n_lo = 0, n_hi = 0, n_flat = 0;
  for (int i = 0; i < 3; ++i) {
    if (A[i] > 0) {
      lo_slope[n_lo] = -B[i] / A[i], lo_offset[n_lo++] = -C[i] / A[i];
    } else if (A[i] < 0) {
      hi_slope[n_hi] = -B[i] / A[i], hi_offset[n_hi++] = -C[i] / A[i];
    } else {
      flat_b[n_flat] = B[i], flat_c[n_flat++] = C[i];
    }
  }
  for (int py = y0; py <= y1; ++py) {
    const double yc = py + 0.5;
    double xl = -1e30, xr = 1e30;
    bool empty = false;
    for (int i = 0; i < n_lo; ++i) xl = std::max(xl, lo_slope[i] * yc + lo_offset[i]);
    for (int i = 0; i < n_hi; ++i) xr = std::min(xr, hi_slope[i] * yc + hi_offset[i]);
    for (int i = 0; i < n_flat; ++i) empty |= flat_b[i] * yc + flat_c[i] < 0;
    if (empty) continue;
    const int x0 = std::max(bx0, int(std::ceil(std::max(xl, -1e9) - 0.5 - kEps)));
    const int x1 = std::min(bx1, int(std::floor(std::min(xr, 1e9) - 0.5 + kEps)));
    if (x0 > x1) continue;
    const double dx0 = x0 + 0.5 - ax, dy0 = yc - ay;
    const float iz0 = float(a.iz + diz_dx * dx0 + diz_dy * dy0);
    const float uz0 = float(a.uz + duz_dx * dx0 + duz_dy * dy0);
    const float vz0 = float(a.vz + dvz_dx * dx0 + dvz_dy * dy0);
    const size_t row = size_t(py) * n_ + x0;
    fill_span(x1 - x0 + 1, iz0, uz0, vz0, float(diz_dx), float(duz_dx), float(dvz_dx), texture,
              light_bits, object, depth_.data() + row, colour_.data() + row, object_.data() + row);
  }
}

#if defined(__AVX512F__) && defined(__AVX512BW__) && defined(__AVX512VBMI__)
// 2x2 supersampling resolve, 16 output pixels per iteration: lights each sample's texel,
// sums the four samples of a pixel, rounds and packs to RGB.
void RasterRenderer::resolve_2x2(uint8_t* rgb) const {
  const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
  const __m512i odd = _mm512_add_epi32(even, _mm512_set1_epi32(1));
  const __m512i byte = _mm512_set1_epi32(255);
  const __m512 scale = _mm512_set1_ps(1.0f / (4.0f * 255.0f));
  const __m512 half = _mm512_set1_ps(0.5f);
  alignas(64) uint8_t pick[64];
  for (int i = 0; i < 64; ++i) pick[i] = uint8_t(i < 48 ? (i / 3) * 4 + i % 3 : 0);
  const __m512i to_rgb = _mm512_load_si512(pick);
  for (int y = 0; y < size_; ++y) {
    const uint32_t* r0 = colour_.data() + size_t(2 * y) * n_;
    const uint32_t* r1 = r0 + n_;
    uint8_t* out = rgb + size_t(y) * size_ * 3;
    for (int x = 0; x < size_; x += 16) {
      const __m512i a0 = _mm512_loadu_si512(r0 + 2 * x), a1 = _mm512_loadu_si512(r0 + 2 * x + 16);
      const __m512i b0 = _mm512_loadu_si512(r1 + 2 * x), b1 = _mm512_loadu_si512(r1 + 2 * x + 16);
      const __m512i t[4] = {
          _mm512_permutex2var_epi32(a0, even, a1), _mm512_permutex2var_epi32(a0, odd, a1),
          _mm512_permutex2var_epi32(b0, even, b1), _mm512_permutex2var_epi32(b0, odd, b1)};
      __m512i sr = _mm512_setzero_si512(), sg = sr, sb = sr;
      for (const __m512i& v : t) {
        const __m512i l = _mm512_srli_epi32(v, 24);
        sr = _mm512_add_epi32(sr, _mm512_mullo_epi32(_mm512_and_si512(v, byte), l));
        sg = _mm512_add_epi32(
            sg, _mm512_mullo_epi32(_mm512_and_si512(_mm512_srli_epi32(v, 8), byte), l));
        sb = _mm512_add_epi32(
            sb, _mm512_mullo_epi32(_mm512_and_si512(_mm512_srli_epi32(v, 16), byte), l));
      }
      auto quantise = [&](__m512i sum) {
        return _mm512_cvttps_epi32(_mm512_fmadd_ps(_mm512_cvtepi32_ps(sum), scale, half));
      };
      const __m512i packed = _mm512_or_si512(
          quantise(sr),
          _mm512_or_si512(_mm512_slli_epi32(quantise(sg), 8), _mm512_slli_epi32(quantise(sb), 16)));
      _mm512_mask_storeu_epi8(out + 3 * x, __mmask64(0xFFFFFFFFFFFFull),
                              _mm512_permutexvar_epi8(to_rgb, packed));
    }
  }
}
#endif

void RasterRenderer::resolve(uint8_t* rgb) const {
  if (!rgb) return;
  const int s = samples_;
#if defined(__AVX512F__) && defined(__AVX512BW__) && defined(__AVX512VBMI__)
  if (s == 2 && size_ % 16 == 0) return resolve_2x2(rgb);
#endif
  const float scale = 1.0f / (255.0f * float(s * s));
  for (int y = 0; y < size_; ++y) {
    for (int x = 0; x < size_; ++x) {
      uint32_t acc[3] = {0, 0, 0};
      for (int sy = 0; sy < s; ++sy) {
        const uint32_t* src = colour_.data() + size_t(y * s + sy) * n_ + size_t(x) * s;
        for (int sx = 0; sx < s; ++sx) {
          const uint32_t t = src[sx];
          const uint32_t l = t >> 24;
          acc[0] += (t & 255u) * l;
          acc[1] += ((t >> 8) & 255u) * l;
          acc[2] += ((t >> 16) & 255u) * l;
        }
      }
      uint8_t* out = rgb + (size_t(y) * size_ + x) * 3;
      for (int k = 0; k < 3; ++k) out[k] = uint8_t(int(float(acc[k]) * scale + 0.5f));
    }
  }
}

int RasterRenderer::count_object(uint8_t object) const {
  return int(std::count(object_.begin(), object_.end(), object));
}

void RasterRenderer::object_coverage(uint8_t object, float* coverage) const {
  std::fill(coverage, coverage + size_t(size_) * size_, 0.0f);
  const float per_sample = 1.0f / float(samples_ * samples_);
  for (int r = 0; r < n_; ++r)
    for (int c = 0; c < n_; ++c)
      if (object_[size_t(r) * n_ + c] == object)
        coverage[size_t(r / samples_) * size_ + c / samples_] += per_sample;
}

int RasterRenderer::count_object_pixels(uint8_t object) const {
  const int s = samples_;
#if defined(__AVX512BW__)
  if (s == 2 && n_ % 64 == 0) {
    // A 64-sample mask per row; a pixel is hit when any of its 2x2 bits is set.
    const __m512i target = _mm512_set1_epi8(char(object));
    int count = 0;
    for (int y = 0; y < size_; ++y) {
      const uint8_t* r0 = object_.data() + size_t(2 * y) * n_;
      for (int x = 0; x < n_; x += 64) {
        const uint64_t m = _mm512_cmpeq_epi8_mask(_mm512_loadu_si512(r0 + x), target) |
                           _mm512_cmpeq_epi8_mask(_mm512_loadu_si512(r0 + n_ + x), target);
        count += __builtin_popcountll((m | (m >> 1)) & 0x5555555555555555ull);
      }
    }
    return count;
  }
#endif
  int count = 0;
  std::vector<uint8_t> hit(static_cast<size_t>(size_));
  for (int y = 0; y < size_; ++y) {
    std::fill(hit.begin(), hit.end(), uint8_t(0));
    for (int sy = 0; sy < s; ++sy) {
      const uint8_t* row = object_.data() + size_t(y * s + sy) * n_;
      for (int x = 0; x < size_; ++x)
        for (int sx = 0; sx < s; ++sx) hit[size_t(x)] |= uint8_t(row[x * s + sx] == object);
    }
    for (uint8_t h : hit) count += h;
  }
  return count;
}

}  // namespace gwrl::envs
