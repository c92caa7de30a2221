// The unimodal visual latents of a whole dataset: every image encoded once by the frozen
// VAE (posterior mean), since the GW trains on latents rather than images. Cached in a
// small binary file tied to the VAE's weights and the dataset, so the four GW variants and
// two regimes of an experiment share one encoding pass.
#pragma once

#include <cstdint>
#include <string>

#include "envs/dataset.h"
#include "models/vae.h"
#include "nn/tensor.h"

namespace gwrl::models {

// [data.size(), latent]: row i is the posterior mean of dataset item i (training and
// held-out alike).
nn::Tensor compute_latents(const VaeModel& vae, const envs::Dataset& data, bool progress,
                           int64_t chunk = 512);

// A key for (VAE weights, dataset identity); a cache with another key is recomputed.
uint64_t latents_key(const VaeModel& vae, const envs::Dataset& data);

// Returns the cached latents at `cache_path` when present with the right key, else
// computes them and writes the cache (an empty path disables caching).
nn::Tensor cached_latents(const VaeModel& vae, const envs::Dataset& data,
                          const std::string& cache_path, bool progress);

void save_latents(const std::string& path, const nn::Tensor& latents, uint64_t key);
// Throws std::runtime_error if the file is missing, malformed, or has another key.
nn::Tensor load_latents(const std::string& path, uint64_t expected_key);

}  // namespace gwrl::models
