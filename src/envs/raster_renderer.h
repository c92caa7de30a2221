// A small software triangle rasteriser for the Factory environment (docs/design.md section 3):
// pinhole camera, near-plane clipping, back-face culling, a 1/z depth buffer, perspective-
// correct texture coordinates, per-triangle light, an object-id buffer, and supersampling
// (several samples per pixel averaged on resolve) as edge and texture anti-aliasing.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace gwrl::envs {

struct Vec3 {
  float x = 0, y = 0, z = 0;
};
inline Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator*(float s, Vec3 a) { return {s * a.x, s * a.y, s * a.z}; }
inline float dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
Vec3 normalized(Vec3 a);

// A texture with power-of-two sides, sampled nearest-texel with wrap-around.
struct RasterTexture {
  int log2_width = 0;
  int log2_height = 0;
  std::vector<uint32_t> texels;  // [height, width], 0x00BBGGRR

  RasterTexture() = default;
  RasterTexture(int log2_w, int log2_h);
  int width() const { return 1 << log2_width; }
  int height() const { return 1 << log2_height; }
  void set(int x, int y, float r, float g, float b);  // channels in [0, 1]
};

uint32_t pack_rgb(float r, float g, float b);  // channels in [0, 1] -> 0x00BBGGRR

// One triangle of the scene, in world space. Triangles are seen from the side where the
// vertices run counter-clockwise; the other side is culled.
struct RasterTriangle {
  Vec3 p[3];
  float u[3] = {0, 0, 0};  // texture coordinates in texels
  float v[3] = {0, 0, 0};
  int texture = 0;
  uint8_t light = 255;  // brightness factor / 255 for the whole face
  uint8_t object = 0;   // written to the object-id buffer
};

// A pinhole camera producing square images; image row 0 is at the top.
struct RasterCamera {
  Vec3 position;
  Vec3 right, up, forward;  // orthonormal world-space axes; up = right x forward
  float focal = 1.0f;       // pixels
  int size = 1;             // image side in pixels

  // Camera at `position` looking along heading `yaw` (rad, counter-clockwise from +x in the
  // x-y plane, z up), tilted down by `pitch_down`, horizontal field of view `hfov`.
  static RasterCamera look(Vec3 position, float yaw, float pitch_down, float hfov, int size);
  // Camera-space coordinates (x right, y up, z forward) of a world point.
  Vec3 to_camera(Vec3 p) const;
};

class RasterRenderer {
 public:
  // `size`: output image side; `samples`: supersampling factor per axis (1 = none).
  RasterRenderer(int size, int samples);

  int size() const { return size_; }
  int samples() const { return samples_; }
  int internal_size() const { return size_ * samples_; }

  void clear(uint32_t background);
  // Draws `triangles` (texture indices into `textures`) seen by `camera`, whose size must be
  // internal_size().
  void draw(const RasterCamera& camera, std::span<const RasterTriangle> triangles,
            std::span<const RasterTexture> textures);
  // Averages the samples into an RGB image [size, size, 3]; null skips it.
  void resolve(uint8_t* rgb) const;
  // Number of samples showing `object`.
  int count_object(uint8_t object) const;
  // Number of output pixels with at least one sample showing `object`.
  int count_object_pixels(uint8_t object) const;
  // The share of each output pixel's samples showing `object`, into `coverage` [size, size].
  void object_coverage(uint8_t object, float* coverage) const;
  // The object buffer, [internal_size, internal_size].
  const std::vector<uint8_t>& objects() const { return object_; }

  static constexpr float kNear = 0.03f;

 private:
  struct ScreenVertex {
    float x, y, iz, uz, vz;  // screen position, 1/z, u/z, v/z
  };
  void draw_clipped(const RasterCamera& camera, const RasterTriangle& t,
                    const RasterTexture& texture);
  void resolve_2x2(uint8_t* rgb) const;
  void raster(const ScreenVertex& a, const ScreenVertex& b, const ScreenVertex& c,
              const RasterTexture& texture, uint32_t light_bits, uint8_t object);

  int size_;
  int samples_;
  int n_;                         // internal_size()
  std::vector<uint32_t> colour_;  // [n, n], texel | light << 24
  std::vector<float> depth_;      // [n, n], 1/z, 0 = empty
  std::vector<uint8_t> object_;   // [n, n]
};

}  // namespace gwrl::envs
