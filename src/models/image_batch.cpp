// Image <-> tensor conversion and dataset batch gathering.
#include "models/image_batch.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace gwrl::models {

namespace {

void write_chw(const uint8_t* hwc, int size, float* chw) {
  const int64_t plane = int64_t(size) * size;
  constexpr float kScale = 1.0f / 255.0f;
  for (int64_t p = 0; p < plane; ++p)
    for (int c = 0; c < 3; ++c) chw[c * plane + p] = float(hwc[p * 3 + c]) * kScale;
}

}  // namespace

nn::Tensor images_to_tensor(const uint8_t* hwc, int64_t count, int size) {
  if (count < 0 || size <= 0) throw std::invalid_argument("images_to_tensor: bad count or size");
  nn::Tensor out({count, 3, size, size});
  const int64_t n = int64_t(size) * size * 3;
  for (int64_t i = 0; i < count; ++i) write_chw(hwc + i * n, size, out.data() + i * n);
  return out;
}

nn::Tensor images_to_tensor(const std::vector<const uint8_t*>& images, int size) {
  if (size <= 0) throw std::invalid_argument("images_to_tensor: bad size");
  const int64_t count = int64_t(images.size());
  nn::Tensor out({count, 3, size, size});
  const int64_t n = int64_t(size) * size * 3;
  for (int64_t i = 0; i < count; ++i) write_chw(images[size_t(i)], size, out.data() + i * n);
  return out;
}

Image tensor_to_image(const nn::Tensor& batch, int64_t i) {
  if (batch.rank() != 4 || batch.dim(1) != 3)
    throw std::invalid_argument("tensor_to_image: expected [N, 3, H, W], got " +
                                batch.shape_string());
  if (i < 0 || i >= batch.dim(0)) throw std::out_of_range("tensor_to_image: index out of range");
  const int h = int(batch.dim(2)), w = int(batch.dim(3));
  const int64_t plane = int64_t(h) * w;
  const float* src = batch.data() + i * 3 * plane;
  Image img(w, h);
  for (int64_t p = 0; p < plane; ++p)
    for (int c = 0; c < 3; ++c) {
      const float v = std::clamp(src[c * plane + p], 0.0f, 1.0f);
      img.rgb[size_t(p * 3 + c)] = uint8_t(std::lround(v * 255.0f));
    }
  return img;
}

nn::Tensor gather_images(const envs::Dataset& data, std::span<const int64_t> indices) {
  const int size = data.image_size();
  std::vector<const uint8_t*> ptrs;
  ptrs.reserve(indices.size());
  for (int64_t i : indices) ptrs.push_back(data.image(i));
  return images_to_tensor(ptrs, size);
}

nn::Tensor gather_attrs(const envs::Dataset& data, std::span<const int64_t> indices) {
  const int d = data.attr_dim();
  nn::Tensor out({int64_t(indices.size()), d});
  for (size_t r = 0; r < indices.size(); ++r)
    std::memcpy(out.data() + r * d, data.attr(indices[r]), sizeof(float) * size_t(d));
  return out;
}

nn::Tensor gather_rows(const nn::Tensor& table, std::span<const int64_t> indices) {
  if (table.rank() != 2)
    throw std::invalid_argument("gather_rows: expected a [M, D] table, got " +
                                table.shape_string());
  const int64_t m = table.dim(0), d = table.dim(1);
  nn::Tensor out({int64_t(indices.size()), d});
  for (size_t r = 0; r < indices.size(); ++r) {
    const int64_t i = indices[r];
    if (i < 0 || i >= m)
      throw std::out_of_range("gather_rows: row " + std::to_string(i) + " of " + std::to_string(m));
    std::memcpy(out.data() + r * d, table.data() + i * d, sizeof(float) * size_t(d));
  }
  return out;
}

nn::Tensor object_weights(const envs::Env& env, const envs::Dataset& data,
                          std::span<const int64_t> indices, float object_weight) {
  const int size = data.image_size();
  const int64_t pixels = int64_t(size) * size;
  nn::Tensor w({int64_t(indices.size()), 1, size, size});  // [N, 1, H, W]
  for (size_t i = 0; i < indices.size(); ++i) {
    float* wi = w.data() + int64_t(i) * pixels;
    const std::span<const float> state(data.state(indices[i]), size_t(data.state_dim()));
    if (!env.object_coverage(state, wi))
      throw std::invalid_argument("object_weight: environment '" + data.env_name() +
                                  "' cannot tell where its object is");
    for (int64_t p = 0; p < pixels; ++p) wi[p] = 1.0f + (object_weight - 1.0f) * wi[p];
  }
  return w;
}

}  // namespace gwrl::models
