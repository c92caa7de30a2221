// Simple Shapes geometry: rotation convention, outlines, position and size, and the
// exactness of the coverage rasteriser (docs/design.md section 2).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "envs/simple_shapes_render.h"

namespace gwrl::envs::shapes {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kN = kImageSize;

ShapeState make(int cls, float x, float y, float size, float theta) {
  ShapeState s;
  s.cls = cls;
  s.x = x;
  s.y = y;
  s.size = size;
  s.theta = theta;
  s.rgb = {200, 100, 50};
  return s;
}

double shoelace(const std::vector<Point>& p) {
  double a = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const Point& u = p[i];
    const Point& v = p[(i + 1) % p.size()];
    a += u.x * v.y - v.x * u.y;
  }
  return std::fabs(a) / 2;
}

std::vector<float> coverage_of(const ShapeState& s) {
  std::vector<Point> outline;
  shape_outline(s, kN, outline);
  std::vector<float> cov(size_t(kN) * kN);
  polygon_coverage(outline, kN, cov.data());
  return cov;
}

std::vector<uint8_t> render(const ShapeState& s) {
  std::vector<uint8_t> img(size_t(kN) * kN * 3);
  render_shape(s, kN, img.data());
  return img;
}

// Coverage-weighted centroid in axes units (y up).
Point centroid(const std::vector<float>& cov) {
  double m = 0, mx = 0, my = 0;
  for (int r = 0; r < kN; ++r)
    for (int c = 0; c < kN; ++c) {
      const double w = cov[size_t(r) * kN + c];
      m += w;
      mx += w * (c + 0.5);
      my += w * (kN - r - 0.5);
    }
  return {mx / m, my / m};
}

TEST(SimpleShapesGeometry, TipPointsUpAtZeroAndLeftAtHalfPi) {
  // The triangle's tip is unit point (0.5, 1): size/2 above the centre at theta = 0.
  auto up = shape_control_points(make(2, 16, 16, 14, 0));
  EXPECT_NEAR(up[0].x, 16, 1e-9);
  EXPECT_NEAR(up[0].y, 23, 1e-9);
  auto left = shape_control_points(make(2, 16, 16, 14, float(kPi / 2)));
  EXPECT_NEAR(left[0].x, 9, 1e-6);
  EXPECT_NEAR(left[0].y, 16, 1e-6);
  // The same in pixels: the tip-up triangle lights rows 9..22 (y from 23 down to 9) and the
  // tip-left one columns 9..22 (float pi/2 leaves a sliver of 1e-7 beyond, hence 1e-4).
  auto cov = coverage_of(make(2, 16, 16, 14, 0));
  for (int r = 0; r < kN; ++r) {
    float row = 0;
    for (int c = 0; c < kN; ++c) row += cov[size_t(r) * kN + c];
    EXPECT_EQ(row > 1e-4f, r >= 9 && r <= 22) << "row " << r;
  }
  auto cov_left = coverage_of(make(2, 16, 16, 14, float(kPi / 2)));
  for (int c = 0; c < kN; ++c) {
    float col = 0;
    for (int r = 0; r < kN; ++r) col += cov_left[size_t(r) * kN + c];
    EXPECT_EQ(col > 1e-4f, c >= 9 && c <= 22) << "column " << c;
  }
  // A triangle's centroid sits a third of the way from the base: (0.5, 1/3) of the box
  // (within what weighting pixel centres by coverage can resolve).
  EXPECT_NEAR(centroid(cov).y, 16 + 14 * (1.0 / 3 - 0.5), 0.03);
  EXPECT_NEAR(centroid(cov_left).x, 16 - 14 * (1.0 / 3 - 0.5), 0.03);
}

TEST(SimpleShapesGeometry, OutlinesHaveTheUnitShapeAreas) {
  // Diamond: diagonals 1 and 1 -> 0.5; triangle: base 0.6, height 1 -> 0.3.
  std::vector<Point> o;
  shape_outline(make(0, 16, 16, 10, 0.7f), kN, o);
  EXPECT_EQ(o.size(), 4u);
  EXPECT_NEAR(shoelace(o), 0.5 * 100, 1e-9);
  shape_outline(make(2, 16, 16, 10, 0.7f), kN, o);
  EXPECT_EQ(o.size(), 3u);
  EXPECT_NEAR(shoelace(o), 0.3 * 100, 1e-9);
  // Egg: the area enclosed by its four Beziers, by Green's theorem on the exact curves.
  const double ctrl[13][2] = {{0.5, 0},   {0.8, 0}, {0.9, 0.1}, {0.9, 0.3}, {0.9, 0.5},
                              {0.7, 1},   {0.5, 1}, {0.3, 1},   {0.1, 0.5}, {0.1, 0.3},
                              {0.1, 0.1}, {0.2, 0}, {0.5, 0}};
  double area = 0;
  for (int seg = 0; seg < 4; ++seg) {
    const auto* q = &ctrl[seg * 3];
    const int steps = 20000;
    for (int i = 0; i < steps; ++i) {
      auto at = [&](double t, int k) {
        const double u = 1 - t;
        return u * u * u * q[0][k] + 3 * u * u * t * q[1][k] + 3 * u * t * t * q[2][k] +
               t * t * t * q[3][k];
      };
      const double t0 = double(i) / steps, t1 = double(i + 1) / steps;
      area += at(t0, 0) * at(t1, 1) - at(t1, 0) * at(t0, 1);
    }
  }
  area = std::fabs(area) / 2;
  shape_outline(make(1, 16, 16, 14, 0.3f), kN, o);
  EXPECT_GT(o.size(), 12u);  // flattened into many segments
  // Agg's 0.5-pixel flatness tolerance leaves the polygon a little inside the curve.
  EXPECT_NEAR(shoelace(o) / (area * 196), 1.0, 0.01);
  EXPECT_LT(shoelace(o), area * 196);
}

TEST(SimpleShapesGeometry, CoverageIsExactArea) {
  for (int cls = 0; cls < 3; ++cls)
    for (float theta : {0.0f, 0.4f, 1.9f, 4.0f}) {
      const ShapeState s = make(cls, 15.3f, 17.8f, 12.6f, theta);
      std::vector<Point> o;
      shape_outline(s, kN, o);
      double sum = 0;
      for (float c : coverage_of(s)) {
        EXPECT_GE(c, 0.0f);
        EXPECT_LE(c, 1.0f);
        sum += c;
      }
      EXPECT_NEAR(sum, shoelace(o), 1e-3) << "class " << cls << " theta " << theta;
    }
}

TEST(SimpleShapesGeometry, PositionAndSizeMoveTheImage) {
  for (int cls = 0; cls < 3; ++cls) {
    const auto base = render(make(cls, 15, 14, 11, 1.1f));
    const auto right = render(make(cls, 16, 14, 11, 1.1f));  // one column right
    const auto up = render(make(cls, 15, 15, 11, 1.1f));     // one row up
    for (int r = 0; r < kN; ++r)
      for (int c = 1; c < kN; ++c)
        for (int k = 0; k < 3; ++k)
          ASSERT_EQ(right[(size_t(r) * kN + c) * 3 + k], base[(size_t(r) * kN + c - 1) * 3 + k]);
    for (int r = 0; r + 1 < kN; ++r)
      for (int c = 0; c < kN; ++c)
        for (int k = 0; k < 3; ++k)
          ASSERT_EQ(up[(size_t(r) * kN + c) * 3 + k], base[(size_t(r + 1) * kN + c) * 3 + k]);
    // Area grows with size squared (the egg's flattening depends a little on its size).
    double a7 = 0, a14 = 0;
    for (float v : coverage_of(make(cls, 16, 16, 7, 0.5f))) a7 += v;
    for (float v : coverage_of(make(cls, 16, 16, 14, 0.5f))) a14 += v;
    EXPECT_NEAR(a14 / a7, 4.0, cls == 1 ? 0.05 : 1e-3);
  }
}

TEST(SimpleShapesGeometry, InteriorIsTheColourAndOutsideIsBlack) {
  const auto img = render(make(0, 16, 16, 14, 0));
  EXPECT_EQ(img[(16 * kN + 16) * 3 + 0], 200);
  EXPECT_EQ(img[(16 * kN + 16) * 3 + 1], 100);
  EXPECT_EQ(img[(16 * kN + 16) * 3 + 2], 50);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(img[k], 0);
}

// Per-pixel coverage against point sampling of the same polygon, including shapes that
// stick out of the image (their outside part must not leak into border pixels).
TEST(SimpleShapesGeometry, CoverageMatchesSupersampling) {
  const ShapeState cases[] = {make(0, 2, 30, 14, 0.3f), make(1, 29.5f, 3, 14, 2.0f),
                              make(2, 16, 1, 13, 3.3f), make(1, 12.4f, 18.9f, 9.3f, 5.1f)};
  const int ss = 32;
  for (const auto& s : cases) {
    std::vector<Point> o;
    shape_outline(s, kN, o);
    const auto cov = coverage_of(s);
    for (int r = 0; r < kN; ++r)
      for (int c = 0; c < kN; ++c) {
        int inside = 0;
        for (int i = 0; i < ss; ++i)
          for (int j = 0; j < ss; ++j) {
            const double px = c + (j + 0.5) / ss, py = r + (i + 0.5) / ss;
            bool in = false;
            for (size_t a = 0, b = o.size() - 1; a < o.size(); b = a++)
              if ((o[a].y > py) != (o[b].y > py) &&
                  px < (o[b].x - o[a].x) * (py - o[a].y) / (o[b].y - o[a].y) + o[a].x)
                in = !in;
            inside += in;
          }
        ASSERT_NEAR(cov[size_t(r) * kN + c], double(inside) / (ss * ss), 0.04)
            << "class " << s.cls << " pixel (" << r << ", " << c << ")";
      }
  }
}

}  // namespace
}  // namespace gwrl::envs::shapes
