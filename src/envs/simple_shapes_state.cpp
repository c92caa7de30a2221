// Simple Shapes states and attribute vectors; hls_to_rgb follows OpenCV's HLS2RGB_f /
// HLS2RGB_b (modules/imgproc/src/color_hsv) for 8-bit images.
#include "envs/simple_shapes_state.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace gwrl::envs::shapes {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

float to_unit(float v, float lo, float range) { return (v - lo) / range * 2.0f - 1.0f; }
float from_unit(float a, float lo, float range) { return (a + 1.0f) * 0.5f * range + lo; }

uint8_t channel_from_unit(float a) {
  const float v = std::round(from_unit(a, 0.0f, 255.0f));
  return uint8_t(std::clamp(v, 0.0f, 255.0f));
}

float wrap_angle(double theta) {
  double t = std::fmod(theta, kTwoPi);
  if (t < 0) t += kTwoPi;
  auto f = float(t);
  return f < float(kTwoPi) ? f : 0.0f;
}

}  // namespace

std::array<uint8_t, 3> hls_to_rgb(int h_in, int l_in, int s_in) {
  if (h_in < 0 || h_in > 255 || l_in < 0 || l_in > 255 || s_in < 0 || s_in > 255)
    throw std::invalid_argument("hls_to_rgb: components must be 0..255");
  float h = float(h_in);
  const float l = float(l_in) * (1.f / 255.f);
  const float s = float(s_in) * (1.f / 255.f);
  float r, g, b;
  if (s == 0) {
    r = g = b = l;
  } else {
    static const int sector_data[6][3] = {{1, 3, 0}, {1, 0, 2}, {3, 0, 1},
                                          {0, 2, 1}, {0, 1, 3}, {2, 1, 0}};
    const float p2 = l <= 0.5f ? l * (1 + s) : l + s - l * s;
    const float p1 = 2 * l - p2;
    h *= 6.0f / 180.0f;
    while (h >= 6) h -= 6;
    const int sector = int(std::floor(h));
    h -= float(sector);
    const float tab[4] = {p2, p1, p1 + (p2 - p1) * (1 - h), p1 + (p2 - p1) * h};
    b = tab[sector_data[sector][0]];
    g = tab[sector_data[sector][1]];
    r = tab[sector_data[sector][2]];
  }
  // saturate_cast<uchar>(float) rounds to nearest, ties to even (cvRound).
  auto cast = [](float v) { return uint8_t(std::clamp(std::lrint(v * 255.f), 0L, 255L)); };
  return {cast(r), cast(g), cast(b)};
}

ShapeState sample_state(Rng& rng) {
  ShapeState s;
  s.cls = int(rng.randint(0, kNumClasses - 1));
  s.x = float(rng.randint(kMinPos, kMaxPos));
  s.y = float(rng.randint(kMinPos, kMaxPos));
  s.size = float(rng.randint(kMinSize, kMaxSize));
  s.theta = wrap_angle(rng.uniform_double() * kTwoPi);
  const int h = int(rng.randint(0, 180));
  const int l = int(rng.randint(kMinLightness, 255));
  const int sat = int(rng.randint(0, 255));
  s.rgb = hls_to_rgb(h, l, sat);
  return s;
}

void encode_attributes(const ShapeState& s, float* attr) {
  for (int c = 0; c < kNumClasses; ++c) attr[c] = s.cls == c ? 1.0f : 0.0f;
  attr[3] = to_unit(s.x, kMinPos, 18.0f);
  attr[4] = to_unit(s.y, kMinPos, 18.0f);
  attr[5] = to_unit(s.size, kMinSize, 7.0f);
  attr[6] = std::cos(s.theta);
  attr[7] = std::sin(s.theta);
  for (int c = 0; c < 3; ++c) attr[8 + c] = to_unit(float(s.rgb[c]), 0.0f, 255.0f);
}

ShapeState decode_attributes(std::span<const float> attr) {
  if (attr.size() != size_t(kAttrDim))
    throw std::invalid_argument("simple-shapes attributes have " + std::to_string(kAttrDim) +
                                " values, got " + std::to_string(attr.size()));
  ShapeState s;
  s.cls = int(std::max_element(attr.begin(), attr.begin() + kNumClasses) - attr.begin());
  s.x = from_unit(attr[3], kMinPos, 18.0f);
  s.y = from_unit(attr[4], kMinPos, 18.0f);
  s.size = from_unit(attr[5], kMinSize, 7.0f);
  s.theta = wrap_angle(std::atan2(double(attr[7]), double(attr[6])));
  for (int c = 0; c < 3; ++c) s.rgb[c] = channel_from_unit(attr[8 + c]);
  return s;
}

void state_to_vector(const ShapeState& s, float* out) {
  out[0] = float(s.cls);
  out[1] = s.x;
  out[2] = s.y;
  out[3] = s.size;
  out[4] = s.theta;
  for (int c = 0; c < 3; ++c) out[5 + c] = float(s.rgb[c]);
}

ShapeState state_from_vector(std::span<const float> v) {
  if (v.size() != size_t(kStateDim))
    throw std::invalid_argument("simple-shapes states have " + std::to_string(kStateDim) +
                                " values, got " + std::to_string(v.size()));
  ShapeState s;
  s.cls = int(std::lround(v[0]));
  if (s.cls < 0 || s.cls >= kNumClasses)
    throw std::invalid_argument("simple-shapes class must be 0, 1 or 2, got " +
                                std::to_string(v[0]));
  s.x = v[1];
  s.y = v[2];
  s.size = v[3];
  s.theta = wrap_angle(v[4]);
  for (int c = 0; c < 3; ++c) s.rgb[c] = uint8_t(std::clamp(std::lround(v[5 + c]), 0L, 255L));
  return s;
}

}  // namespace gwrl::envs::shapes
