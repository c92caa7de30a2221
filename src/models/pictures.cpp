// Latent traversals, reconstruction grids and translation pictures.
#include "models/pictures.h"

#include <algorithm>
#include <stdexcept>

#include "envs/env.h"
#include "models/image_batch.h"

namespace gwrl::models {

namespace {

Image tile(const Image& img, int scale) { return scale > 1 ? upscale(img, scale) : img; }

Image from_hwc(const uint8_t* hwc, int size) {
  Image img(size, size);
  std::copy_n(hwc, size_t(size) * size * 3, img.rgb.data());
  return img;
}

Image render_decoded(const envs::Env& env, const nn::Tensor& decoded, int64_t row,
                     const AttrLayout& layout) {
  const int64_t d = decoded.dim(1);
  const std::vector<float> attr =
      renderable_attributes(std::span<const float>(decoded.data() + row * d, size_t(d)), layout);
  Image img(env.image_size(), env.image_size());
  env.render_attributes(attr, img.rgb.data());
  return img;
}

}  // namespace

int picture_scale(int image_size) { return image_size <= 32 ? 3 : 1; }

std::vector<float> default_traversal_offsets() {
  std::vector<float> o;
  for (int i = -4; i <= 4; ++i) o.push_back(0.5f * float(i));
  return o;
}

Image vae_traversal(const VaeModel& vae, const uint8_t* image, std::span<const float> offsets,
                    int scale) {
  const int64_t cols = int64_t(offsets.size());
  if (cols % 2 != 1 || offsets[size_t(cols / 2)] != 0.0f)
    throw std::invalid_argument(
        "vae_traversal: need an odd number of offsets with 0 in the middle");
  const int size = vae.image_size();
  const int64_t latent = vae.latent_dim();
  const nn::Tensor mean = vae.encode_mean(images_to_tensor(image, 1, size));
  nn::Tensor z({latent * cols, latent});
  for (int64_t r = 0; r < latent; ++r)
    for (int64_t c = 0; c < cols; ++c) {
      float* row = z.data() + (r * cols + c) * latent;
      std::copy_n(mean.data(), latent, row);
      row[r] += offsets[size_t(c)];
    }
  const nn::Tensor decoded = vae.decode(z);
  std::vector<Image> tiles;
  for (int64_t i = 0; i < decoded.dim(0); ++i)
    tiles.push_back(tile(tensor_to_image(decoded, i), scale));
  return tile_images(tiles, int(cols));
}

Image reconstruction_grid(const VaeModel& vae, const envs::Dataset& data,
                          std::span<const int64_t> items, int columns, int scale) {
  const nn::Tensor images = gather_images(data, items);
  const nn::Tensor recon = vae.decode(vae.encode_mean(images));
  std::vector<Image> tiles;
  const int64_t n = int64_t(items.size());
  for (int64_t b = 0; b < n; b += columns) {
    const int64_t e = std::min<int64_t>(n, b + columns);
    for (int pass = 0; pass < 2; ++pass)
      for (int64_t i = b; i < b + columns; ++i) {
        if (i < e)
          tiles.push_back(tile(tensor_to_image(pass == 0 ? images : recon, i), scale));
        else
          tiles.push_back(Image(data.image_size() * scale, data.image_size() * scale, 0));
      }
  }
  return tile_images(tiles, columns);
}

std::vector<float> renderable_attributes(std::span<const float> decoded, const AttrLayout& layout) {
  if (int(decoded.size()) != layout.dim())
    throw std::invalid_argument("renderable_attributes: expected " + std::to_string(layout.dim()) +
                                " values");
  std::vector<float> out(decoded.begin(), decoded.end());
  if (layout.classes > 0) {
    const auto best = std::max_element(out.begin(), out.begin() + layout.classes) - out.begin();
    for (int c = 0; c < layout.classes; ++c) out[size_t(c)] = c == best ? 1.0f : 0.0f;
  }
  for (size_t k = size_t(layout.classes); k < out.size(); ++k)
    out[k] = std::clamp(out[k], -1.0f, 1.0f);
  return out;
}

Image gw_translation_picture(const GwModel& gw, const VaeModel& vae, const nn::Tensor& v_latents,
                             const envs::Dataset& data, std::span<const int64_t> items, int scale) {
  const auto env = envs::make_env(data.env_name());
  const nn::Tensor v = gather_rows(v_latents, items), a = gather_attrs(data, items);
  const nn::Tensor imagined = vae.decode(gw.translate(Modality::kAttr, Modality::kV, a));
  const nn::Tensor read = gw.translate(Modality::kV, Modality::kAttr, v);
  std::vector<Image> tiles;
  for (size_t i = 0; i < items.size(); ++i) {
    tiles.push_back(tile(from_hwc(data.image(items[i]), data.image_size()), scale));
    tiles.push_back(tile(tensor_to_image(imagined, int64_t(i)), scale));
    tiles.push_back(tile(render_decoded(*env, read, int64_t(i), gw.attr_layout()), scale));
  }
  return tile_images(tiles, 3, 2);
}

Image avae_translation_picture(const AvaeModel& avae, const envs::Dataset& data,
                               std::span<const int64_t> items, int scale) {
  const auto env = envs::make_env(data.env_name());
  const nn::Tensor images = gather_images(data, items), a = gather_attrs(data, items);
  const nn::Tensor imagined = avae.decode(Modality::kV, avae.encode_mean(Modality::kAttr, a));
  const nn::Tensor read = avae.decode(Modality::kAttr, avae.encode_mean(Modality::kV, images));
  std::vector<Image> tiles;
  for (size_t i = 0; i < items.size(); ++i) {
    tiles.push_back(tile(from_hwc(data.image(items[i]), data.image_size()), scale));
    tiles.push_back(tile(tensor_to_image(imagined, int64_t(i)), scale));
    tiles.push_back(tile(render_decoded(*env, read, int64_t(i), avae.attr_layout()), scale));
  }
  return tile_images(tiles, 3, 2);
}

}  // namespace gwrl::models
