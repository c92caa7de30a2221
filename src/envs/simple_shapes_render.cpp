// Simple Shapes rasteriser. Coverage uses the signed-area accumulation of font rasterisers
// (font-rs / stb_truetype v2): each edge deposits its exact trapezoid areas into a per-row
// buffer, whose running sum is the pixel coverage. Bezier flattening reproduces Agg's
// curve4_div (agg_curves.cpp, approximation scale 1, no angle tolerance), as matplotlib
// applies it in device space.
#include "envs/simple_shapes_render.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace gwrl::envs::shapes {
namespace {

// Unit-box outlines (docs/design.md section 2).
constexpr Point kDiamond[] = {{0.5, 0}, {1, 0.3}, {0.5, 1}, {0, 0.3}};
constexpr Point kTriangle[] = {{0.5, 1}, {0.2, 0}, {0.8, 0}};
constexpr Point kEgg[] = {{0.5, 0},   {0.8, 0}, {0.9, 0.1}, {0.9, 0.3}, {0.9, 0.5},
                          {0.7, 1},   {0.5, 1}, {0.3, 1},   {0.1, 0.5}, {0.1, 0.3},
                          {0.1, 0.1}, {0.2, 0}, {0.5, 0}};

std::span<const Point> unit_outline(int cls) {
  switch (cls) {
    case 0:
      return kDiamond;
    case 1:
      return kEgg;
    case 2:
      return kTriangle;
  }
  throw std::invalid_argument("simple-shapes class must be 0, 1 or 2, got " + std::to_string(cls));
}

// Agg's curve4_div::recursive_bezier with distance tolerance 0.5 px and angle tolerance 0:
// it stops where the control points are within tolerance of the chord.
void recursive_bezier(double x1, double y1, double x2, double y2, double x3, double y3, double x4,
                      double y4, int level, std::vector<Point>& out) {
  constexpr double kTolSq = 0.25, kCollinearityEps = 1e-30;
  if (level > 32) return;
  const double x12 = (x1 + x2) / 2, y12 = (y1 + y2) / 2;
  const double x23 = (x2 + x3) / 2, y23 = (y2 + y3) / 2;
  const double x34 = (x3 + x4) / 2, y34 = (y3 + y4) / 2;
  const double x123 = (x12 + x23) / 2, y123 = (y12 + y23) / 2;
  const double x234 = (x23 + x34) / 2, y234 = (y23 + y34) / 2;
  const double x1234 = (x123 + x234) / 2, y1234 = (y123 + y234) / 2;
  const double dx = x4 - x1, dy = y4 - y1;
  double d2 = std::fabs((x2 - x4) * dy - (y2 - y4) * dx);
  double d3 = std::fabs((x3 - x4) * dy - (y3 - y4) * dx);
  const int kind = (int(d2 > kCollinearityEps) << 1) + int(d3 > kCollinearityEps);
  auto sq = [](double ax, double ay, double bx, double by) {
    return (bx - ax) * (bx - ax) + (by - ay) * (by - ay);
  };
  switch (kind) {
    case 0: {  // all collinear, or p1 == p4
      double k = dx * dx + dy * dy;
      if (k == 0) {
        d2 = sq(x1, y1, x2, y2);
        d3 = sq(x4, y4, x3, y3);
      } else {
        k = 1 / k;
        d2 = k * ((x2 - x1) * dx + (y2 - y1) * dy);
        d3 = k * ((x3 - x1) * dx + (y3 - y1) * dy);
        if (d2 > 0 && d2 < 1 && d3 > 0 && d3 < 1) return;
        d2 = d2 <= 0   ? sq(x2, y2, x1, y1)
             : d2 >= 1 ? sq(x2, y2, x4, y4)
                       : sq(x2, y2, x1 + d2 * dx, y1 + d2 * dy);
        d3 = d3 <= 0   ? sq(x3, y3, x1, y1)
             : d3 >= 1 ? sq(x3, y3, x4, y4)
                       : sq(x3, y3, x1 + d3 * dx, y1 + d3 * dy);
      }
      if (d2 > d3) {
        if (d2 < kTolSq) {
          out.push_back({x2, y2});
          return;
        }
      } else if (d3 < kTolSq) {
        out.push_back({x3, y3});
        return;
      }
      break;
    }
    case 1:
      if (d3 * d3 <= kTolSq * (dx * dx + dy * dy)) {
        out.push_back({x23, y23});
        return;
      }
      break;
    case 2:
      if (d2 * d2 <= kTolSq * (dx * dx + dy * dy)) {
        out.push_back({x23, y23});
        return;
      }
      break;
    default:
      if ((d2 + d3) * (d2 + d3) <= kTolSq * (dx * dx + dy * dy)) {
        out.push_back({x23, y23});
        return;
      }
      break;
  }
  recursive_bezier(x1, y1, x12, y12, x123, y123, x1234, y1234, level + 1, out);
  recursive_bezier(x1234, y1234, x234, y234, x34, y34, x4, y4, level + 1, out);
}

// Deposits the signed area of the edge p0 -> p1, already inside 0 <= y <= rows and with
// 0 <= x <= width, into `acc` (rows of `stride` = width + 2 cells).
void accumulate_edge(Point p0, Point p1, int stride, float* acc) {
  if (p0.y == p1.y) return;
  float dir = 1.0f;
  if (p0.y > p1.y) {
    std::swap(p0, p1);
    dir = -1.0f;
  }
  const double dxdy = (p1.x - p0.x) / (p1.y - p0.y);
  double x = p0.x;
  const int row_end = int(std::ceil(p1.y));
  for (int row = int(p0.y); row < row_end; ++row) {
    float* line = acc + size_t(row) * stride;
    const double dy = std::min(double(row + 1), p1.y) - std::max(double(row), p0.y);
    const double xnext = x + dxdy * dy;
    const auto d = float(dy) * dir;
    const double x0 = std::min(x, xnext), x1 = std::max(x, xnext);
    const double x0floor = std::floor(x0);
    const int x0i = int(x0floor);
    const int x1i = int(std::ceil(x1));
    if (x1i <= x0i + 1) {  // within one pixel column: split by the mean x
      const auto xmf = float(0.5 * (x + xnext) - x0floor);
      line[x0i] += d - d * xmf;
      line[x0i + 1] += d * xmf;
    } else {
      const auto s = float(1.0 / (x1 - x0));
      const auto x0f = float(x0 - x0floor);
      const float a0 = 0.5f * s * (1.0f - x0f) * (1.0f - x0f);
      const auto x1f = float(x1 - std::ceil(x1) + 1.0);
      const float am = 0.5f * s * x1f * x1f;
      line[x0i] += d * a0;
      if (x1i == x0i + 2) {
        line[x0i + 1] += d * (1.0f - a0 - am);
      } else {
        const float a1 = s * (1.5f - x0f);
        line[x0i + 1] += d * (a1 - a0);
        for (int xi = x0i + 2; xi < x1i - 1; ++xi) line[xi] += d * s;
        const float a2 = a1 + float(x1i - x0i - 3) * s;
        line[x1i - 1] += d * (1.0f - a2 - am);
      }
      line[x1i] += d * am;
    }
    x = xnext;
  }
}

// Clips an edge to the rows 0..size and clamps its x to 0..size, splitting where it crosses
// x = 0 or x = size: area left of the image still counts for the pixels to its right.
void add_clipped_edge(Point a, Point b, int size, float* acc) {
  const double n = size;
  if (a.y == b.y) return;
  // Vertical clip.
  const double ylo = std::max(std::min(a.y, b.y), 0.0), yhi = std::min(std::max(a.y, b.y), n);
  if (ylo >= yhi) return;
  auto at_y = [&](double y) {
    const double t = (y - a.y) / (b.y - a.y);
    return Point{a.x + t * (b.x - a.x), y};
  };
  Point p = a.y < b.y ? at_y(ylo) : at_y(yhi);
  Point q = a.y < b.y ? at_y(yhi) : at_y(ylo);
  if (a.y < b.y ? a.y >= 0 : a.y <= n) p = a;  // keep exact endpoints when inside
  if (a.y < b.y ? b.y <= n : b.y >= 0) q = b;
  // Horizontal split at x = 0 and x = size.
  Point pieces[4] = {p};
  int count = 1;
  double cuts[2];
  int ncuts = 0;
  for (double cx : {0.0, n})
    if ((p.x - cx) * (q.x - cx) < 0) cuts[ncuts++] = (cx - p.x) / (q.x - p.x);
  if (ncuts == 2 && cuts[0] > cuts[1]) std::swap(cuts[0], cuts[1]);
  for (int i = 0; i < ncuts; ++i)
    pieces[count++] = {p.x + cuts[i] * (q.x - p.x), p.y + cuts[i] * (q.y - p.y)};
  pieces[count++] = q;
  for (int i = 0; i + 1 < count; ++i) {
    Point u = pieces[i], v = pieces[i + 1];
    u.x = std::clamp(u.x, 0.0, n);
    v.x = std::clamp(v.x, 0.0, n);
    accumulate_edge(u, v, size + 2, acc);
  }
}

}  // namespace

std::vector<Point> shape_control_points(const ShapeState& s) {
  const double c = std::cos(double(s.theta)), sn = std::sin(double(s.theta));
  std::vector<Point> pts;
  for (Point u : unit_outline(s.cls)) {
    const double dx = u.x - 0.5, dy = u.y - 0.5;
    pts.push_back({s.x + s.size * (c * dx - sn * dy), s.y + s.size * (sn * dx + c * dy)});
  }
  return pts;
}

void shape_outline(const ShapeState& s, int image_size, std::vector<Point>& out) {
  out.clear();
  std::vector<Point> pts = shape_control_points(s);
  for (auto& p : pts) p.y = image_size - p.y;  // device space: y down, as Agg flattens there
  if (s.cls != 1) {
    out = pts;
    return;
  }
  out.push_back(pts[0]);
  for (int seg = 0; seg < 4; ++seg) {
    const Point* q = &pts[size_t(seg) * 3];
    recursive_bezier(q[0].x, q[0].y, q[1].x, q[1].y, q[2].x, q[2].y, q[3].x, q[3].y, 0, out);
    out.push_back(q[3]);
  }
  out.pop_back();  // the last point closes onto the first
}

namespace {

// The rows and columns a polygon can touch, clipped to the image: [r0, r1) x [c0, c1).
struct Bounds {
  int r0, r1, c0, c1;
};

Bounds bounds_of(std::span<const Point> polygon, int size) {
  double x0 = 1e30, x1 = -1e30, y0 = 1e30, y1 = -1e30;
  for (const Point& p : polygon) {
    x0 = std::min(x0, p.x);
    x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
  }
  auto clip = [size](double v) { return int(std::clamp(v, 0.0, double(size))); };
  Bounds b{clip(std::floor(y0)), clip(std::ceil(y1)), clip(std::floor(x0)),
           clip(std::ceil(x1) + 1)};
  if (b.r1 < b.r0) b.r1 = b.r0;
  return b;
}

// Accumulates the polygon's edges into `acc` ([size, size + 2]); only rows b.r0..b.r1 are
// cleared first, since nothing lands outside them.
void accumulate_polygon(std::span<const Point> polygon, int size, const Bounds& b, float* acc) {
  const int stride = size + 2;
  std::fill(acc + size_t(b.r0) * stride, acc + size_t(b.r1) * stride, 0.0f);
  for (size_t i = 0; i < polygon.size(); ++i)
    add_clipped_edge(polygon[i], polygon[(i + 1) % polygon.size()], size, acc);
}

// Agg's 8-bit coverage: the cell area in 1/256 units, truncated, at most 255.
uint32_t agg_cover(float coverage) { return std::min(255u, uint32_t(coverage * 256.0f)); }

// matplotlib's fixed_blender_rgba_plain on an opaque black pixel, in its integer
// arithmetic; full coverage copies the colour (Agg's blend_solid_hspan).
uint8_t blend_over_black(uint32_t c, uint32_t cover) {
  if (cover == 255) return uint8_t(c);
  if (cover == 0) return 0;
  return uint8_t((c * 256 * cover) / (65280 + cover));
}

}  // namespace

void polygon_coverage(std::span<const Point> polygon, int image_size, float* coverage) {
  const int stride = image_size + 2;
  thread_local std::vector<float> acc;
  acc.resize(size_t(stride) * image_size);
  std::fill(coverage, coverage + size_t(image_size) * image_size, 0.0f);
  if (polygon.size() < 3) return;
  const Bounds b = bounds_of(polygon, image_size);
  accumulate_polygon(polygon, image_size, b, acc.data());
  for (int row = b.r0; row < b.r1; ++row) {
    const float* line = acc.data() + size_t(row) * stride;
    float* out = coverage + size_t(row) * image_size;
    float sum = 0.0f;
    for (int x = b.c0; x < b.c1; ++x) {
      sum += line[x];
      out[x] = std::min(1.0f, std::fabs(sum));
    }
  }
}

void render_shape(const ShapeState& s, int image_size, uint8_t* rgb, EdgeMode mode) {
  thread_local std::vector<Point> outline;
  thread_local std::vector<float> acc;
  shape_outline(s, image_size, outline);
  const int stride = image_size + 2;
  acc.resize(size_t(stride) * image_size);
  std::fill(rgb, rgb + size_t(image_size) * image_size * 3, uint8_t(0));
  const Bounds b = bounds_of(outline, image_size);
  accumulate_polygon(outline, image_size, b, acc.data());
  const uint32_t colour[3] = {s.rgb[0], s.rgb[1], s.rgb[2]};
  for (int row = b.r0; row < b.r1; ++row) {
    const float* line = acc.data() + size_t(row) * stride;
    uint8_t* out = rgb + size_t(row) * image_size * 3;
    float sum = 0.0f;
    for (int x = b.c0; x < b.c1; ++x) {
      sum += line[x];
      const float a = std::min(1.0f, std::fabs(sum));
      const uint32_t cover = mode == EdgeMode::kThreshold ? (a >= 0.5f ? 255u : 0u) : agg_cover(a);
      for (int k = 0; k < 3; ++k) out[3 * x + k] = blend_over_black(colour[k], cover);
    }
  }
}

}  // namespace gwrl::envs::shapes
