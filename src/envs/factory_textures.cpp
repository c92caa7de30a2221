// Procedural textures of the Factory hall (ours), generated in code at start-up: concrete
// floor with slab seams, lane lines and a hatched zone; four walls that each look different
// (windows / brick / roller door / painted bands with boards) so the view reveals the pose;
// ceiling lights; prop surfaces. Features are kept coarse (>= 3 cm) so they do not alias.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>

#include "envs/factory_world.h"

namespace gwrl::envs::factory {
namespace {

struct Rgb {
  float r, g, b;
};
Rgb operator*(float s, Rgb c) { return {s * c.r, s * c.g, s * c.b}; }
Rgb mix(Rgb a, Rgb b, float t) {
  return {a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t};
}

float hash2(int x, int y, int seed) {
  uint32_t h = uint32_t(x) * 0x8da6b343u ^ uint32_t(y) * 0xd8163841u ^ uint32_t(seed) * 0xcb1ab31fu;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return float(h & 0xFFFFFFu) / float(0x1000000);
}

// Smooth value noise in [0, 1) with features of size `cell` metres.
float noise(float x, float y, float cell, int seed) {
  const float fx = x / cell, fy = y / cell;
  const int ix = int(std::floor(fx)), iy = int(std::floor(fy));
  float tx = fx - float(ix), ty = fy - float(iy);
  tx = tx * tx * (3 - 2 * tx);
  ty = ty * ty * (3 - 2 * ty);
  const float a = hash2(ix, iy, seed), b = hash2(ix + 1, iy, seed);
  const float c = hash2(ix, iy + 1, seed), d = hash2(ix + 1, iy + 1, seed);
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
}

bool in_box(float x, float y, float x0, float y0, float x1, float y1) {
  return x >= x0 && x < x1 && y >= y0 && y < y1;
}

float dist_to_grid(float v, float period) {
  const float m = v - period * std::floor(v / period);
  return std::min(m, period - m);
}

// Paints a texture of 2^lw x 2^lh texels covering `w` x `h` metres; `f(x, y)` gets the
// texel centre in metres, y from the top.
RasterTexture paint(int lw, int lh, float w, float h, const std::function<Rgb(float, float)>& f) {
  RasterTexture t(lw, lh);
  for (int ty = 0; ty < t.height(); ++ty)
    for (int tx = 0; tx < t.width(); ++tx) {
      const Rgb c = f((float(tx) + 0.5f) * w / float(t.width()), (float(ty) + 0.5f) * h / float(t.height()));
      t.set(tx, ty, c.r, c.g, c.b);
    }
  return t;
}

const Rgb kYellow{0.92f, 0.74f, 0.08f};
const Rgb kBlack{0.08f, 0.08f, 0.08f};

Rgb hazard(float x, float y, float period) {
  return dist_to_grid(x + y, period) < 0.25f * period ? kBlack : kYellow;
}

// Floor: 8 m x 8 m, texture row 0 along the north wall; wx, wy are world coordinates.
Rgb floor_texel(float u, float v) {
  const float wx = u - kHalfHall, wy = kHalfHall - v;
  const float grain = 0.06f * noise(u, v, 0.5f, 1) + 0.04f * noise(u, v, 0.12f, 2);
  Rgb c = (0.46f + grain) * Rgb{1.0f, 0.98f, 0.94f};
  if (noise(u, v, 0.7f, 3) > 0.82f) c = 0.75f * c;  // oil stains
  if (dist_to_grid(u, 2.0f) < 0.02f || dist_to_grid(v, 2.0f) < 0.02f) c = 0.7f * c;  // seams
  // Lane lines: a square loop around the middle and a dashed walkway to the north wall.
  const float lane = 2.6f, half_line = 0.05f;
  const bool on_loop = (std::abs(std::abs(wx) - lane) < half_line && std::abs(wy) < lane + half_line) ||
                       (std::abs(std::abs(wy) - lane) < half_line && std::abs(wx) < lane + half_line);
  if (on_loop) c = kYellow;
  if (std::abs(wx + 0.4f) < half_line && wy > lane && dist_to_grid(wy, 0.6f) > 0.15f)
    c = Rgb{0.9f, 0.9f, 0.88f};
  // Hatched keep-clear zone in front of the south roller door.
  if (wy < -3.25f && std::abs(wx) < 1.5f) c = hazard(wx, wy, 0.4f);
  // Blue parking bay for forklifts in the south-west.
  if (in_box(wx, wy, -3.6f, -3.6f, -2.0f, -2.9f)) c = Rgb{0.15f, 0.3f, 0.6f};
  return c;
}

Rgb ceiling_texel(float u, float v) {
  Rgb c = (0.28f + 0.04f * noise(u, v, 0.5f, 4)) * Rgb{1, 1, 1};
  if (dist_to_grid(u + 1.0f, 2.0f) < 0.3f && dist_to_grid(v + 1.0f, 2.0f) < 0.6f) c = Rgb{1, 1, 0.95f};
  return c;
}

// Walls: u in [0, 8] m left to right as seen from inside, v in [0, 3] m from the top.
Rgb north_texel(float u, float v) {  // cream wall, dark dado, four large windows
  const float z = kWallHeight - v;
  Rgb c = (0.82f + 0.05f * noise(u, v, 0.4f, 5)) * Rgb{1.0f, 0.93f, 0.74f};
  if (z < 1.0f) c = Rgb{0.22f, 0.3f, 0.27f};
  if (z > 2.85f) c = Rgb{0.3f, 0.3f, 0.32f};
  for (int i = 0; i < 4; ++i) {
    const float cx = 1.0f + 2.0f * float(i);
    if (std::abs(u - cx) < 0.7f && z > 1.35f && z < 2.65f) {
      c = Rgb{0.2f, 0.2f, 0.22f};  // frame
      if (std::abs(u - cx) < 0.64f && z > 1.41f && z < 2.59f)
        c = mix(Rgb{0.5f, 0.68f, 0.88f}, Rgb{0.78f, 0.88f, 0.98f}, (z - 1.4f) / 1.2f);
      if (std::abs(u - cx) < 0.03f || std::abs(z - 2.0f) < 0.03f) c = Rgb{0.2f, 0.2f, 0.22f};
    }
  }
  return c;
}

Rgb east_texel(float u, float v) {  // red brick, a white band and a grey electrical panel
  const float z = kWallHeight - v;
  const float course = 0.25f, brick = 0.5f;
  const int row = int(std::floor(z / course));
  const float shifted = u + (row & 1 ? 0.5f * brick : 0.0f);
  const int col = int(std::floor(shifted / brick));
  const float tint = 0.9f + 0.25f * hash2(col, row, 6);
  Rgb c = tint * Rgb{0.72f, 0.26f, 0.15f};
  if (dist_to_grid(z, course) < 0.025f || dist_to_grid(shifted, brick) < 0.025f)
    c = Rgb{0.68f, 0.66f, 0.6f};
  if (z > 2.0f && z < 2.25f) c = Rgb{0.92f, 0.92f, 0.9f};
  if (in_box(u, z, 1.2f, 0.9f, 2.2f, 1.9f)) {
    c = Rgb{0.55f, 0.57f, 0.6f};
    if (in_box(u, z, 1.55f, 1.45f, 1.85f, 1.75f)) c = kYellow;  // warning sign
  }
  return c;
}

Rgb south_texel(float u, float v) {  // ribbed steel cladding around a big roller door
  const float z = kWallHeight - v;
  const float rib = 0.5f + 0.5f * std::cos(2 * kPi * u / 0.3f);
  Rgb c = (0.8f + 0.12f * rib) * Rgb{0.56f, 0.66f, 0.8f};
  const float door = std::abs(u - kHalfHall);  // the door is centred on the wall
  if (door < 1.5f && z < 2.6f) {
    c = (dist_to_grid(z, 0.2f) < 0.03f ? 0.55f : 0.7f) * Rgb{0.62f, 0.62f, 0.6f};
  } else if (door < 1.75f && z < 2.85f) {
    c = hazard(u, z, 0.35f);  // striped door frame
  }
  return c;
}

Rgb west_texel(float u, float v) {  // blue lower band, white top, orange stripe, boards
  const float z = kWallHeight - v;
  Rgb c = z < 1.2f ? Rgb{0.14f, 0.28f, 0.62f} : (0.86f + 0.04f * noise(u, v, 0.5f, 7)) * Rgb{1, 1, 1};
  if (z >= 1.2f && z < 1.38f) c = Rgb{0.95f, 0.5f, 0.1f};
  if (in_box(u, z, 0.6f, 1.6f, 1.2f, 2.4f)) c = Rgb{0.8f, 0.1f, 0.1f};   // fire cabinet
  if (in_box(u, z, 4.6f, 1.6f, 5.2f, 2.4f)) c = Rgb{0.8f, 0.1f, 0.1f};
  if (in_box(u, z, 5.9f, 1.55f, 7.3f, 2.45f)) {                          // notice board
    c = Rgb{0.12f, 0.45f, 0.2f};
    if (in_box(u, z, 6.1f, 1.75f, 6.6f, 2.25f) || in_box(u, z, 6.8f, 1.9f, 7.1f, 2.3f))
      c = Rgb{0.95f, 0.95f, 0.9f};
  }
  return c;
}

// Prop surfaces: 1 m x 1 m, repeated.
Rgb wood_texel(float u, float v) {
  const int plank = int(std::floor(v / 0.2f));
  Rgb c = (0.8f + 0.3f * hash2(plank, 0, 8) + 0.1f * noise(u, v, 0.15f, 9)) * Rgb{0.6f, 0.42f, 0.22f};
  if (dist_to_grid(v, 0.2f) < 0.02f) c = 0.55f * c;
  if (dist_to_grid(u, 1.0f) < 0.06f) c = Rgb{0.38f, 0.25f, 0.12f};
  return c;
}

Rgb metal_texel(float u, float v) {
  Rgb c = (0.9f + 0.1f * noise(u, v, 0.3f, 10)) * Rgb{0.35f, 0.45f, 0.58f};
  if (dist_to_grid(u, 0.5f) < 0.02f) c = Rgb{0.15f, 0.18f, 0.22f};
  if (std::abs(u - 0.42f) < 0.03f && std::abs(v - 0.5f) < 0.12f) c = Rgb{0.85f, 0.85f, 0.85f};
  return c;
}

Rgb rack_texel(float u, float v) {
  if (dist_to_grid(u, 1.0f) < 0.05f || dist_to_grid(v, 0.5f) < 0.04f) return Rgb{0.92f, 0.45f, 0.08f};
  const int box = int(std::floor(u / 0.33f)) + 7 * int(std::floor(v / 0.5f));
  if (dist_to_grid(u, 0.33f) < 0.03f || hash2(box, 1, 11) < 0.2f) return Rgb{0.1f, 0.1f, 0.12f};
  return (0.8f + 0.3f * hash2(box, 2, 12)) * Rgb{0.72f, 0.56f, 0.36f};
}

Rgb machine_texel(float u, float v) {
  Rgb c = Rgb{0.22f, 0.5f, 0.33f};
  if (in_box(dist_to_grid(u, 1.0f), v, 0.0f, 0.2f, 0.15f, 0.5f)) c = Rgb{0.85f, 0.85f, 0.8f};
  if (v > 0.88f) c = hazard(u, v, 0.2f);
  return c;
}

Rgb cardboard_texel(float u, float v) {
  Rgb c = (0.85f + 0.2f * noise(u, v, 0.25f, 13)) * Rgb{0.76f, 0.6f, 0.4f};
  if (dist_to_grid(u, 0.5f) < 0.02f || dist_to_grid(v, 0.45f) < 0.02f) c = Rgb{0.35f, 0.27f, 0.18f};
  if (std::abs(dist_to_grid(u, 0.5f) - 0.25f) < 0.03f) c = Rgb{0.85f, 0.8f, 0.65f};  // tape
  return c;
}

}  // namespace

float texels_per_metre_u(int texture) {
  return texture == kCeilingTexture ? 16.0f : 32.0f;
}

float texels_per_metre_v(int texture) {
  switch (texture) {
    case kCeilingTexture: return 16.0f;
    case kNorthWall: case kEastWall: case kSouthWall: case kWestWall: return 128.0f / kWallHeight;
    default: return 32.0f;
  }
}

std::vector<RasterTexture> make_textures() {
  std::vector<RasterTexture> t(kTextureCount);
  const float hall = 2 * kHalfHall;
  t[kFloorTexture] = paint(8, 8, hall, hall, floor_texel);
  t[kCeilingTexture] = paint(7, 7, hall, hall, ceiling_texel);
  t[kNorthWall] = paint(8, 7, hall, kWallHeight, north_texel);
  t[kEastWall] = paint(8, 7, hall, kWallHeight, east_texel);
  t[kSouthWall] = paint(8, 7, hall, kWallHeight, south_texel);
  t[kWestWall] = paint(8, 7, hall, kWallHeight, west_texel);
  t[kWoodTexture] = paint(5, 5, 1, 1, wood_texel);
  t[kMetalTexture] = paint(5, 5, 1, 1, metal_texel);
  t[kRackTexture] = paint(5, 5, 1, 1, rack_texel);
  t[kMachineTexture] = paint(5, 5, 1, 1, machine_texel);
  t[kCardboardTexture] = paint(5, 5, 1, 1, cardboard_texel);
  return t;
}

}  // namespace gwrl::envs::factory
