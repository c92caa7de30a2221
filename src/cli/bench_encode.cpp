// `gwrl bench nn` cases for image-encoder inference (VaeModel::encode_mean, running batch-norm
// statistics, no graph) at the batch sizes that matter: 1 and 8 images per call are what a
// policy's rollout encodes per step (one or eight environment copies), 256 is the chunk of
// dataset encoding. The policy's image path is bound by these small batches.
#include <cmath>
#include <stdexcept>
#include <string>

#include "cli/bench_nn.h"
#include "models/vae.h"
#include "nn/op_trace.h"
#include "util/rng.h"

namespace gwrl::cli {
namespace {

// latent 0: the environment's default.
void bench_encode(const char* env, const char* tag, int width, int latent,
                  const BenchSettings& settings, nlohmann::json& out) {
  models::VaeConfig config = models::default_vae_config(env);
  config.env = env;
  config.width = width;
  if (latent > 0) config.latent_dim = latent;
  const models::VaeModel vae(config, 3);
  const int side = vae.image_size();
  Rng rng(5);
  double macs_per_image = 0.0;  // from the encoder's own layers
  {
    nn::OpTrace trace;
    vae.encode_mean(nn::Tensor::uniform({1, 3, side, side}, 0.0f, 1.0f, rng));
    macs_per_image = double(trace.macs());
  }
  for (const int64_t batch : {int64_t{1}, int64_t{8}, int64_t{256}}) {
    // About the same number of images per timed repetition at every batch size.
    const int64_t calls = std::max<int64_t>(1, 512 / batch / (side / 32));
    const nn::Tensor images = nn::Tensor::uniform({batch, 3, side, side}, 0.0f, 1.0f, rng);
    float sink = 0.0f;
    BenchSettings s = settings;
    s.min_seconds = std::min(settings.min_seconds, 2.0);
    s.min_steps = 3;
    const Timing t = time_repeated(s, [&] {
      for (int64_t c = 0; c < calls; ++c) sink += vae.encode_mean(images)[0];
    });
    if (!std::isfinite(sink)) throw std::runtime_error("bench encode: non-finite latent");
    const double images_per_s = double(calls * batch) / t.best_s;
    const std::string key = std::string("vae_encode_") + tag + "_b" + std::to_string(batch) + "_";
    out[key + "images_per_s"] = images_per_s;
    out[key + "gflops"] = 2.0 * macs_per_image * images_per_s / 1e9;
  }
}

const BenchCaseRegistrar encode_ss_case(
    {"vae_encode_ss", "Simple Shapes VAE encoder (width 64) inference at batch 1, 8, 256", 13,
     [](const BenchSettings& s, nlohmann::json& o) {
       bench_encode("simple-shapes", "ss_w64", 64, 0, s, o);
     }});
const BenchCaseRegistrar encode_factory_case(
    {"vae_encode_factory",
     "Factory VAE encoder (128x128; width 16, and 64 with latent 32 as `standard`) inference "
     "at batch 1, 8, 256",
     14, [](const BenchSettings& s, nlohmann::json& o) {
       bench_encode("factory", "factory_w16", 16, 0, s, o);
       bench_encode("factory", "factory_w64", 64, 32, s, o);
     }});

}  // namespace

}  // namespace gwrl::cli
