// Pictures of the representation models as PNG-ready images: VAE latent traversals laid
// out as in the paper's appendix "VAE exploration" (rows = latent dimensions, columns =
// offsets added to that dimension, the middle column offset 0, i.e. the unchanged latent
// of the input decoded), reconstruction grids, and GW / AVAE translations (the image
// imagined from an attribute vector and the attributes read from an image, rendered back
// by the environment, next to the true image).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "envs/dataset.h"
#include "models/avae.h"
#include "models/gw.h"
#include "models/vae.h"
#include "util/image.h"

namespace gwrl::models {

// -2, -1.5, ..., 2 (9 columns, 0 in the middle).
std::vector<float> default_traversal_offsets();

// `image` is [H, W, 3] uint8. Offsets must be an odd count with 0 in the middle. Tiles are
// upscaled by `scale` and separated by 1 pixel: the result is
// (offsets * (H * scale + 1) + 1) wide and (latent * (H * scale + 1) + 1) high.
Image vae_traversal(const VaeModel& vae, const uint8_t* image, std::span<const float> offsets,
                    int scale = 2);

// Originals and their reconstructions in alternating rows, `columns` images per row.
Image reconstruction_grid(const VaeModel& vae, const envs::Dataset& data,
                          std::span<const int64_t> items, int columns = 8, int scale = 2);

// Turns a decoded attribute vector (class probabilities | continuous) into the one-hot,
// clamped vector an environment renders.
std::vector<float> renderable_attributes(std::span<const float> decoded, const AttrLayout& layout);

// One row per item: true image | image imagined from its attributes (attr -> GW -> v latent
// -> VAE decoder) | the attributes read from the image (v -> GW -> attr) rendered by the env.
Image gw_translation_picture(const GwModel& gw, const VaeModel& vae, const nn::Tensor& v_latents,
                             const envs::Dataset& data, std::span<const int64_t> items,
                             int scale = 2);
// The same for the AVAE (v decoded from the attribute posterior mean, attr from the image's).
Image avae_translation_picture(const AvaeModel& avae, const envs::Dataset& data,
                               std::span<const int64_t> items, int scale = 2);

// A readable default upscaling: 3 for 32-pixel images, 1 for 128-pixel ones.
int picture_scale(int image_size);

}  // namespace gwrl::models
