// The state of a Simple Shapes image (class, position, size, rotation, colour), sampled
// with the dataset's ranges, and its 11-value attribute vector (docs/design.md section 2,
// after the authors' Simple Shapes code). Colours follow OpenCV's 8-bit HLS convention.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "util/rng.h"

namespace gwrl::envs::shapes {

inline constexpr int kImageSize = 32;
inline constexpr int kNumClasses = 3;            // 0 diamond, 1 egg, 2 triangle
inline constexpr int kAttrDim = 11;              // one-hot class (3), x, y, size, cos, sin, r, g, b
inline constexpr int kStateDim = 8;              // class, x, y, size, theta, r, g, b
inline constexpr int kMinPos = 7, kMaxPos = 24;  // sampled positions, pixels
inline constexpr int kMinSize = 7, kMaxSize = 14;  // sampled sizes, pixels
inline constexpr int kMinLightness = 46;           // OpenCV HLS, L in 46..255

struct ShapeState {
  int cls = 0;
  float x = 16, y = 16;  // centre, axes units (pixels), y up
  float size = 10;
  float theta = 0;  // radians in [0, 2 pi); 0 = tip up, pi/2 = tip left
  std::array<uint8_t, 3> rgb{255, 255, 255};
};

// OpenCV's cv2.cvtColor(COLOR_HLS2RGB) on one uint8 pixel: H in 0..180 (degrees / 2),
// L and S in 0..255; float32 arithmetic and round-half-even as OpenCV does.
std::array<uint8_t, 3> hls_to_rgb(int h, int l, int s);

// Draws a state with the dataset's ranges: class uniform, x, y integers 7..24, size integer
// 7..14, theta uniform [0, 2 pi), colour from uniform HLS (H 0..180, L 46..255, S 0..255).
ShapeState sample_state(Rng& rng);

// Attribute vector (11 values, each in [-1, 1]).
void encode_attributes(const ShapeState& s, float* attr);
// The inverse, for any vector (a model's output too): class = argmax of the first three,
// theta = atan2(sin, cos), colour rounded and clamped; x, y, size stay continuous.
ShapeState decode_attributes(std::span<const float> attr);

void state_to_vector(const ShapeState& s, float* out);  // [kStateDim]
ShapeState state_from_vector(std::span<const float> v);

}  // namespace gwrl::envs::shapes
