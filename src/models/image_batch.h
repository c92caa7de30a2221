// Conversions between the datasets' and environments' 8-bit HWC images and the float NCHW
// tensors in [0, 1] the image models take, plus gathering dataset rows into batches.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "envs/dataset.h"
#include "envs/env.h"
#include "nn/tensor.h"
#include "util/image.h"

namespace gwrl::models {

// `count` images of size x size x 3 bytes, back to back -> [count, 3, size, size] in [0, 1].
nn::Tensor images_to_tensor(const uint8_t* hwc, int64_t count, int size);
// The same for separately stored images (e.g. one per environment).
nn::Tensor images_to_tensor(const std::vector<const uint8_t*>& images, int size);
// Image i of a [N, 3, H, W] batch, clamped to [0, 1] and rounded to 8 bits.
Image tensor_to_image(const nn::Tensor& batch, int64_t i);

// Dataset items `indices` as image [N, 3, H, W], attribute [N, attr_dim] tensors.
nn::Tensor gather_images(const envs::Dataset& data, std::span<const int64_t> indices);
nn::Tensor gather_attrs(const envs::Dataset& data, std::span<const int64_t> indices);
// Per-pixel reconstruction weights [N, 1, H, W] of dataset items `indices`: 1 where the
// environment's object does not show, `object_weight` where it covers the whole pixel, in
// proportion between (Env::object_coverage of each item's raw state). Throws when the
// environment cannot tell where its object is.
nn::Tensor object_weights(const envs::Env& env, const envs::Dataset& data,
                          std::span<const int64_t> indices, float object_weight);
// Rows `indices` of a [M, D] tensor -> [N, D].
nn::Tensor gather_rows(const nn::Tensor& table, std::span<const int64_t> indices);

}  // namespace gwrl::models
