// Dataset latents and their cache file: "GWLATENT" magic, version, rows, cols, key, then
// rows * cols float32 values (little-endian, as this machine writes them).
#include "models/latents.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "models/image_batch.h"
#include "models/model_io.h"
#include "util/progress.h"
#include "util/rng.h"

namespace gwrl::models {

namespace {

constexpr char kMagic[8] = {'G', 'W', 'L', 'A', 'T', 'E', 'N', 'T'};
constexpr uint32_t kVersion = 1;

struct Header {
  char magic[8];
  uint32_t version;
  uint32_t reserved;
  int64_t rows, cols;
  uint64_t key;
};

}  // namespace

nn::Tensor compute_latents(const VaeModel& vae, const envs::Dataset& data, bool progress,
                           int64_t chunk) {
  if (data.image_size() != vae.image_size())
    throw std::invalid_argument("compute_latents: dataset images are " +
                                std::to_string(data.image_size()) + " pixels, the VAE takes " +
                                std::to_string(vae.image_size()));
  const int64_t n = data.size(), d = vae.latent_dim();
  nn::Tensor out({n, d});
  ProgressBar bar("latents", n, progress);
  std::vector<int64_t> idx;
  for (int64_t b = 0; b < n; b += chunk) {
    const int64_t e = std::min(n, b + chunk);
    idx.resize(size_t(e - b));
    std::iota(idx.begin(), idx.end(), b);
    const nn::Tensor mean = vae.encode_mean(gather_images(data, idx), chunk);
    std::memcpy(out.data() + b * d, mean.data(), sizeof(float) * size_t(mean.numel()));
    bar.update(e);
  }
  bar.finish();
  return out;
}

uint64_t latents_key(const VaeModel& vae, const envs::Dataset& data) {
  uint64_t k = module_fingerprint(vae.module());
  k = mix_seed(k, data.seed());
  k = mix_seed(k, uint64_t(data.size()));
  for (char c : data.env_name()) k = mix_seed(k, uint64_t(uint8_t(c)));
  // A few images, so a regenerated dataset with the same seed but other content differs.
  const int64_t bytes = int64_t(data.image_size()) * data.image_size() * 3;
  for (int64_t i : {int64_t(0), data.size() / 2, data.size() - 1}) {
    const uint8_t* img = data.image(i);
    for (int64_t j = 0; j < bytes; j += 97) k = mix_seed(k, img[j]);
  }
  return k;
}

void save_latents(const std::string& path, const nn::Tensor& latents, uint64_t key) {
  if (latents.rank() != 2) throw std::invalid_argument("save_latents: expected [N, D]");
  Header h{};
  std::memcpy(h.magic, kMagic, sizeof kMagic);
  h.version = kVersion;
  h.rows = latents.dim(0);
  h.cols = latents.dim(1);
  h.key = key;
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw std::runtime_error("cannot write " + tmp);
    out.write(reinterpret_cast<const char*>(&h), sizeof h);
    out.write(reinterpret_cast<const char*>(latents.data()),
              std::streamsize(sizeof(float) * size_t(latents.numel())));
    if (!out) throw std::runtime_error("error writing " + tmp);
  }
  std::filesystem::rename(tmp, path);
}

nn::Tensor load_latents(const std::string& path, uint64_t expected_key) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open latents file " + path);
  Header h{};
  in.read(reinterpret_cast<char*>(&h), sizeof h);
  if (!in || std::memcmp(h.magic, kMagic, sizeof kMagic) != 0)
    throw std::runtime_error(path + " is not a gwrl latents file");
  if (h.version != kVersion)
    throw std::runtime_error(path + ": latents version " + std::to_string(h.version) +
                             ", expected " + std::to_string(kVersion));
  if (h.key != expected_key)
    throw std::runtime_error(path + " holds latents of another VAE or dataset");
  if (h.rows < 0 || h.cols <= 0) throw std::runtime_error(path + ": bad latents shape");
  nn::Tensor t({h.rows, h.cols});
  in.read(reinterpret_cast<char*>(t.data()), std::streamsize(sizeof(float) * size_t(t.numel())));
  if (!in) throw std::runtime_error(path + ": truncated latents file");
  return t;
}

nn::Tensor cached_latents(const VaeModel& vae, const envs::Dataset& data,
                          const std::string& cache_path, bool progress) {
  const uint64_t key = latents_key(vae, data);
  if (!cache_path.empty() && std::filesystem::exists(cache_path)) {
    try {
      return load_latents(cache_path, key);
    } catch (const std::runtime_error&) {
      // Stale or damaged cache: recompute below and overwrite it.
    }
  }
  nn::Tensor latents = compute_latents(vae, data, progress);
  if (!cache_path.empty()) save_latents(cache_path, latents, key);
  return latents;
}

}  // namespace gwrl::models
