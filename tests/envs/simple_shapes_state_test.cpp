// Simple Shapes sampling ranges, OpenCV HLS colours and the attribute vector.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <vector>

#include "envs/simple_shapes.h"
#include "envs/simple_shapes_render.h"

namespace gwrl::envs::shapes {
namespace {

using Rgb = std::array<uint8_t, 3>;

TEST(SimpleShapesState, HlsToRgbFollowsOpenCv) {
  // Pure hues at L = 128, S = 255: p2 = 1, p1 = 2*128/255 - 1 = 1/255, so the other
  // channels are 1, not 0, as cv2.cvtColor gives.
  EXPECT_EQ(hls_to_rgb(0, 128, 255), (Rgb{255, 1, 1}));
  EXPECT_EQ(hls_to_rgb(60, 128, 255), (Rgb{1, 255, 1}));
  EXPECT_EQ(hls_to_rgb(120, 128, 255), (Rgb{1, 1, 255}));
  EXPECT_EQ(hls_to_rgb(180, 128, 255), (Rgb{255, 1, 1}));  // H = 180 wraps to 0 degrees
  // Yellow (60 degrees) at L = 100, S = 200: p2 = l (1 + s) = 178.43, p1 = 21.57.
  EXPECT_EQ(hls_to_rgb(30, 100, 200), (Rgb{178, 178, 22}));
  EXPECT_EQ(hls_to_rgb(77, 46, 0), (Rgb{46, 46, 46}));  // no saturation: grey at L
  EXPECT_EQ(hls_to_rgb(77, 255, 131), (Rgb{255, 255, 255}));
  EXPECT_THROW(hls_to_rgb(0, 256, 0), std::invalid_argument);
}

TEST(SimpleShapesState, SamplingRanges) {
  Rng rng(7);
  std::set<int> classes, xs, ys, sizes;
  double theta_min = 10, theta_max = -10;
  int dark = 255;
  for (int i = 0; i < 20000; ++i) {
    const ShapeState s = sample_state(rng);
    classes.insert(s.cls);
    for (float v : {s.x, s.y, s.size}) ASSERT_EQ(v, std::floor(v));  // integers
    xs.insert(int(s.x));
    ys.insert(int(s.y));
    sizes.insert(int(s.size));
    theta_min = std::min(theta_min, double(s.theta));
    theta_max = std::max(theta_max, double(s.theta));
    // L >= 46 means the brightest channel is at least 46 (it is p2 >= l).
    dark = std::min(dark, int(*std::max_element(s.rgb.begin(), s.rgb.end())));
  }
  EXPECT_EQ(classes, (std::set<int>{0, 1, 2}));
  EXPECT_EQ(*xs.begin(), 7);
  EXPECT_EQ(*xs.rbegin(), 24);
  EXPECT_EQ(xs.size(), 18u);
  EXPECT_EQ(*ys.begin(), 7);
  EXPECT_EQ(*ys.rbegin(), 24);
  EXPECT_EQ(*sizes.begin(), 7);
  EXPECT_EQ(*sizes.rbegin(), 14);
  EXPECT_EQ(sizes.size(), 8u);
  EXPECT_GE(theta_min, 0.0);
  EXPECT_LT(theta_max, 2 * std::numbers::pi);
  EXPECT_LT(theta_min, 0.01);
  EXPECT_GT(theta_max, 2 * std::numbers::pi - 0.01);
  EXPECT_GE(dark, 46);
  EXPECT_LT(dark, 60);
}

TEST(SimpleShapesState, AttributesRoundTrip) {
  Rng rng(11);
  for (int i = 0; i < 2000; ++i) {
    const ShapeState s = sample_state(rng);
    float a[kAttrDim];
    encode_attributes(s, a);
    for (float v : a) {
      ASSERT_GE(v, -1.0f);
      ASSERT_LE(v, 1.0f);
    }
    EXPECT_EQ(a[0] + a[1] + a[2], 1.0f);
    EXPECT_EQ(a[s.cls], 1.0f);
    const ShapeState d = decode_attributes(a);
    EXPECT_EQ(d.cls, s.cls);
    EXPECT_NEAR(d.x, s.x, 1e-4);
    EXPECT_NEAR(d.y, s.y, 1e-4);
    EXPECT_NEAR(d.size, s.size, 1e-4);
    EXPECT_NEAR(std::remainder(d.theta - s.theta, 2 * std::numbers::pi), 0.0, 1e-5);
    EXPECT_EQ(d.rgb, s.rgb);
  }
  // The ends of the ranges: x = 7 -> -1, x = 25 -> +1, size 7 -> -1, 14 -> +1.
  ShapeState s;
  s.x = 7;
  s.y = 25;
  s.size = 14;
  s.rgb = {0, 255, 0};
  float a[kAttrDim];
  encode_attributes(s, a);
  EXPECT_FLOAT_EQ(a[3], -1);
  EXPECT_FLOAT_EQ(a[4], 1);
  EXPECT_FLOAT_EQ(a[5], 1);
  EXPECT_FLOAT_EQ(a[8], -1);
  EXPECT_FLOAT_EQ(a[9], 1);
}

TEST(SimpleShapesState, DecodesAnyModelOutput) {
  // A soft, unnormalised class part, off-unit (cos, sin) and colours past the range.
  const float a[kAttrDim] = {0.2f, 0.7f, 0.1f, 0.0f, 0.5f, -1.0f, 0.0f, -0.3f, 1.4f, -2.0f, 0.0f};
  const ShapeState s = decode_attributes(a);
  EXPECT_EQ(s.cls, 1);
  EXPECT_FLOAT_EQ(s.x, 16);
  EXPECT_FLOAT_EQ(s.y, 20.5f);
  EXPECT_FLOAT_EQ(s.size, 7);
  EXPECT_NEAR(s.theta, 1.5 * std::numbers::pi, 1e-6);
  EXPECT_EQ(s.rgb, (Rgb{255, 0, 128}));
  // ...and renders: render_attributes of encoded attributes is the state's own image.
  SimpleShapesEnv env;
  Rng rng(3);
  const ShapeState t = sample_state(rng);
  float enc[kAttrDim];
  encode_attributes(t, enc);
  std::vector<uint8_t> from_attr(32 * 32 * 3), direct(32 * 32 * 3);
  env.render_attributes(enc, from_attr.data());
  render_shape(t, 32, direct.data());
  int diff = 0;
  for (size_t i = 0; i < direct.size(); ++i)
    diff = std::max(diff, std::abs(from_attr[i] - direct[i]));
  EXPECT_LE(diff, 1);  // float round trip of x, y, size, theta
  EXPECT_THROW(decode_attributes(std::span<const float>(a, 10)), std::invalid_argument);
}

TEST(SimpleShapesState, StateVectorRoundTrip) {
  Rng rng(5);
  const ShapeState s = sample_state(rng);
  float v[kStateDim];
  state_to_vector(s, v);
  const ShapeState t = state_from_vector(v);
  EXPECT_EQ(t.cls, s.cls);
  EXPECT_EQ(t.x, s.x);
  EXPECT_EQ(t.theta, s.theta);
  EXPECT_EQ(t.rgb, s.rgb);
  v[0] = 3;
  EXPECT_THROW(state_from_vector(v), std::invalid_argument);
}

}  // namespace
}  // namespace gwrl::envs::shapes
