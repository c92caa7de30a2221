// PNG encoding via Debian's libstb (stb_image_write); grid helpers for pictures.
#include "util/image.h"

#include <stb_image_write.h>

#include <algorithm>
#include <stdexcept>

namespace gwrl {

void write_png(const std::string& path, const Image& image) {
  if (!stbi_write_png(path.c_str(), image.width, image.height, 3, image.rgb.data(),
                      image.width * 3))
    throw std::runtime_error("cannot write PNG " + path);
}

std::vector<uint8_t> encode_png(const Image& image) {
  std::vector<uint8_t> out;
  auto sink = [](void* ctx, void* data, int size) {
    auto* v = static_cast<std::vector<uint8_t>*>(ctx);
    v->insert(v->end(), static_cast<uint8_t*>(data), static_cast<uint8_t*>(data) + size);
  };
  if (!stbi_write_png_to_func(sink, &out, image.width, image.height, 3, image.rgb.data(),
                              image.width * 3))
    throw std::runtime_error("PNG encoding failed");
  return out;
}

Image tile_images(const std::vector<Image>& tiles, int columns, int pad, uint8_t pad_value) {
  if (tiles.empty()) return Image();
  const int tw = tiles[0].width, th = tiles[0].height;
  columns = std::max(1, std::min<int>(columns, int(tiles.size())));
  const int rows = (int(tiles.size()) + columns - 1) / columns;
  Image out(columns * tw + (columns + 1) * pad, rows * th + (rows + 1) * pad, pad_value);
  for (size_t i = 0; i < tiles.size(); ++i) {
    if (tiles[i].width != tw || tiles[i].height != th)
      throw std::invalid_argument("tile_images: tiles differ in size");
    const int ox = pad + int(i % columns) * (tw + pad), oy = pad + int(i / columns) * (th + pad);
    for (int y = 0; y < th; ++y)
      std::copy_n(tiles[i].pixel(0, y), size_t(tw) * 3, out.pixel(ox, oy + y));
  }
  return out;
}

Image upscale(const Image& image, int factor) {
  Image out(image.width * factor, image.height * factor);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x)
      std::copy_n(image.pixel(x / factor, y / factor), 3, out.pixel(x, y));
  return out;
}

}  // namespace gwrl
