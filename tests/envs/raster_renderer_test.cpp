// Tests of the software rasteriser behind the Factory environment: perspective-correct
// texturing against analytic ray casting, depth test, near-plane clipping, back-face culling
// and the supersampled edge coverage.
#include "envs/raster_renderer.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>

namespace gwrl::envs {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

// A texture whose texel (u, v) stores u in red and v in green, so an image tells which
// texel each pixel sampled.
RasterTexture coordinate_texture() {
  RasterTexture t(8, 8);
  for (int v = 0; v < 256; ++v)
    for (int u = 0; u < 256; ++u) t.texels[size_t(v) * 256 + u] = uint32_t(u) | (uint32_t(v) << 8);
  return t;
}

// A floor quad z = 0 over x in [x0, x1], y in [-8, 8], u = 16 x, v = 16 (y + 8).
std::vector<RasterTriangle> floor_quad(float x0, float x1, uint8_t object = 1) {
  const Vec3 p[4] = {{x0, -8, 0}, {x1, -8, 0}, {x1, 8, 0}, {x0, 8, 0}};
  const int idx[2][3] = {{0, 1, 2}, {0, 2, 3}};
  std::vector<RasterTriangle> tris;
  for (const auto& t : idx) {
    RasterTriangle tri;
    for (int k = 0; k < 3; ++k) {
      tri.p[k] = p[t[k]];
      tri.u[k] = 16 * p[t[k]].x;
      tri.v[k] = 16 * (p[t[k]].y + 8);
    }
    tri.object = object;
    tris.push_back(tri);
  }
  return tris;
}

TEST(RasterRenderer, TexturingIsPerspectiveCorrect) {
  const int n = 64;
  RasterRenderer r(n, 1);
  const RasterCamera cam = RasterCamera::look({0, 0, 1}, 0, 0.5f, kPi / 2, n);
  const std::vector<RasterTexture> tex = {coordinate_texture()};
  r.clear(0);
  r.draw(cam, floor_quad(0.05f, 15.9f), tex);
  std::vector<uint8_t> rgb(size_t(n) * n * 3);
  r.resolve(rgb.data());
  int checked = 0, exact = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      // Ray through the pixel centre, intersected with z = 0.
      const float cx = (x + 0.5f - 0.5f * n) / cam.focal, cy = -(y + 0.5f - 0.5f * n) / cam.focal;
      const Vec3 dir = cam.forward + cx * cam.right + cy * cam.up;
      if (dir.z >= -1e-3f) continue;
      const float t = -cam.position.z / dir.z;
      const float wx = cam.position.x + t * dir.x, wy = cam.position.y + t * dir.y;
      if (wx < 0.1f || wx > 15.8f || std::abs(wy) > 7.9f) continue;
      const int eu = int(std::floor(16 * wx)) & 255, ev = int(std::floor(16 * (wy + 8))) & 255;
      const uint8_t* px = &rgb[(size_t(y) * n + x) * 3];
      ++checked;
      exact += px[0] == eu && px[1] == ev;
      ASSERT_LE(std::abs(int(px[0]) - eu), 1) << x << "," << y;
      ASSERT_LE(std::abs(int(px[1]) - ev), 1) << x << "," << y;
    }
  EXPECT_GT(checked, n * n / 3);
  EXPECT_GT(exact, checked * 95 / 100);
}

TEST(RasterRenderer, NearerSurfaceWinsInEitherOrder) {
  const int n = 32;
  const RasterCamera cam = RasterCamera::look({0, 0, 1}, 0, 0.5f, kPi / 2, n);
  const std::vector<RasterTexture> tex = {coordinate_texture()};
  // A wall facing the camera at x = 3 (object 2) in front of the floor beyond it.
  std::vector<RasterTriangle> wall;
  const Vec3 w[4] = {{3, 8, 0}, {3, -8, 0}, {3, -8, 0.5f}, {3, 8, 0.5f}};
  for (const auto& t : {std::array<int, 3>{0, 1, 2}, std::array<int, 3>{0, 2, 3}}) {
    RasterTriangle tri;
    for (int k = 0; k < 3; ++k) tri.p[k] = w[t[size_t(k)]];
    tri.object = 2;
    wall.push_back(tri);
  }
  const auto ground = floor_quad(0.05f, 15.9f, 1);
  RasterRenderer a(n, 1), b(n, 1);
  a.clear(0);
  a.draw(cam, wall, tex);
  a.draw(cam, ground, tex);
  b.clear(0);
  b.draw(cam, ground, tex);
  b.draw(cam, wall, tex);
  EXPECT_EQ(a.objects(), b.objects());
  EXPECT_GT(a.count_object(2), 0);
  EXPECT_GT(a.count_object(1), 0);
}

TEST(RasterRenderer, ClipsGeometryBehindTheCamera) {
  const int n = 24, s = 2;
  const RasterCamera cam = RasterCamera::look({0, 0, 1}, 0, 0.5f, kPi / 2, n * s);
  const std::vector<RasterTexture> tex = {coordinate_texture()};
  std::vector<uint8_t> behind(size_t(n) * n * 3), front(behind.size());
  RasterRenderer r(n, s);
  r.clear(0);
  r.draw(cam, floor_quad(-5.0f, 15.9f), tex);  // crosses the camera plane
  r.resolve(behind.data());
  const int objects_behind = r.count_object(1);
  r.clear(0);
  r.draw(cam, floor_quad(0.0f, 15.9f), tex);  // the part the camera can see anyway
  r.resolve(front.data());
  EXPECT_EQ(objects_behind, r.count_object(1));
  int differing = 0;
  for (size_t i = 0; i < front.size(); ++i)
    differing += std::abs(int(front[i]) - int(behind[i])) > 1;
  EXPECT_LT(differing, int(front.size() / 100));
}

TEST(RasterRenderer, CullsBackFaces) {
  const int n = 32;
  const RasterCamera cam = RasterCamera::look({0, 0, 1}, 0, 0.5f, kPi / 2, n);
  const std::vector<RasterTexture> tex = {coordinate_texture()};
  auto ground = floor_quad(0.05f, 15.9f);
  RasterRenderer r(n, 1);
  r.clear(0);
  r.draw(cam, ground, tex);
  EXPECT_GT(r.count_object(1), 0);
  for (auto& t : ground) std::swap(t.p[1], t.p[2]);  // now facing down, away from the camera
  r.clear(0);
  r.draw(cam, ground, tex);
  EXPECT_EQ(r.count_object(1), 0);
  for (auto& t : ground) std::swap(t.p[1], t.p[2]), t.texture = 1;  // visible again, bad texture
  EXPECT_THROW(r.draw(cam, ground, tex), std::out_of_range);
}

TEST(RasterRenderer, SupersamplingGivesPartialCoverageAtEdges) {
  // A white rectangle at depth 1 whose left edge falls on the middle of output column 10:
  // that column is half covered, columns to its right fully.
  const int n = 32, s = 2;
  const RasterCamera cam = RasterCamera::look({0, 0, 0}, 0, 0, kPi / 2, n * s);
  RasterTexture white(0, 0);
  white.set(0, 0, 1, 1, 1);
  const std::vector<RasterTexture> tex = {white};
  // Camera space x right = world -y, up = world z, forward = world x.
  const float left = (10.5f * s - 0.5f * n * s) / cam.focal;
  const float right = (30.0f * s - 0.5f * n * s) / cam.focal;  // on a pixel boundary
  const Vec3 q[4] = {{1, -left, -0.5f}, {1, -right, -0.5f}, {1, -right, 0.5f}, {1, -left, 0.5f}};
  std::vector<RasterTriangle> tris;
  for (const auto& t : {std::array<int, 3>{0, 1, 2}, std::array<int, 3>{0, 2, 3}}) {
    RasterTriangle tri;
    for (int k = 0; k < 3; ++k) tri.p[k] = q[t[size_t(k)]];
    if (dot(cross(tri.p[1] - tri.p[0], tri.p[2] - tri.p[0]), Vec3{-1, 0, 0}) < 0)
      std::swap(tri.p[1], tri.p[2]);
    tri.object = 3;
    tris.push_back(tri);
  }
  RasterRenderer r(n, s);
  r.clear(0);
  r.draw(cam, tris, tex);
  std::vector<uint8_t> rgb(size_t(n) * n * 3);
  r.resolve(rgb.data());
  const int row = n / 2;
  auto red = [&](int x) { return int(rgb[(size_t(row) * n + x) * 3]); };
  EXPECT_EQ(red(9), 0);
  EXPECT_NEAR(red(10), 128, 1);
  EXPECT_EQ(red(11), 255);
  int lit = 0;
  for (size_t i = 0; i < rgb.size(); i += 3) lit += rgb[i] > 0;
  EXPECT_EQ(r.count_object_pixels(3), lit);        // a pixel shows the quad iff some sample does
  EXPECT_EQ(r.count_object(3), 4 * lit - 2 * 16);  // the 16 half-covered pixels of column 10
}

}  // namespace
}  // namespace gwrl::envs
