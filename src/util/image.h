// 8-bit RGB images in memory (row-major, interleaved HWC, row 0 at the top, as PNG
// stores them) and PNG output through stb_image_write.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace gwrl {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;  // [height, width, 3]

  Image() = default;
  Image(int w, int h, uint8_t fill = 0) : width(w), height(h), rgb(size_t(w) * h * 3, fill) {}
  uint8_t* pixel(int x, int y) { return &rgb[(size_t(y) * width + x) * 3]; }
  const uint8_t* pixel(int x, int y) const { return &rgb[(size_t(y) * width + x) * 3]; }
};

// Writes a PNG; throws std::runtime_error with the path on failure.
void write_png(const std::string& path, const Image& image);
// Encodes a PNG into memory (for HTTP responses).
std::vector<uint8_t> encode_png(const Image& image);

// Lays `tiles` (all the same size) out in a grid of `columns`, `pad` pixels apart.
Image tile_images(const std::vector<Image>& tiles, int columns, int pad = 1,
                  uint8_t pad_value = 64);
// Nearest-neighbour upscaling by an integer factor, so small images stay readable.
Image upscale(const Image& image, int factor);

}  // namespace gwrl
