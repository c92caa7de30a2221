// `gwrl bench nn` cases for the representation models' training steps: the Simple Shapes GW
// of the `cpu` preset (docs/design.md section 5: encoders and decoders 128 x 3, the four losses
// with the full-regime coefficients, Adam) on random latents and attribute vectors, and the
// Factory VAE (docs/design.md section 4, 128x128) at the standard preset's widths and batch.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "cli/bench_nn.h"
#include "models/gw.h"
#include "models/gw_losses.h"
#include "models/model_config.h"
#include "models/vae.h"
#include "nn/optim.h"
#include "util/rng.h"

namespace gwrl::cli {
namespace {

constexpr int kVaeLatent = 12;  // the Simple Shapes VAE latent the GW reads

// A random attribute batch in the dataset's layout: a one-hot class, the rest in [-1, 1].
nn::Tensor random_attrs(int64_t n, const models::AttrLayout& layout, Rng& rng) {
  nn::Tensor a = nn::Tensor::uniform({n, layout.dim()}, -1.0f, 1.0f, rng);
  for (int64_t i = 0; i < n; ++i) {
    float* row = a.data() + i * layout.dim();
    const int cls = int(rng.randint(0, layout.classes - 1));
    for (int c = 0; c < layout.classes; ++c) row[c] = c == cls ? 1.0f : 0.0f;
  }
  return a;
}

void bench_gw_train(const BenchSettings& settings, nlohmann::json& out) {
  const models::GwConfig config = models::gw_preset("simple-shapes", "cpu", models::GwVariant::kGw,
                                                    models::Regime::kFull);
  models::GwModel gw(config, kVaeLatent, 7);
  nn::AdamOptions adam;
  adam.lr = config.lr;
  nn::Adam optimiser(gw.module().parameters(), adam);
  Rng rng(11);
  const int64_t b = config.batch_size;
  models::GwBatch batch;
  batch.paired_v = nn::Tensor::randn({b, kVaeLatent}, rng);
  batch.paired_attr = random_attrs(b, gw.attr_layout(), rng);
  batch.v = nn::Tensor::randn({b, kVaeLatent}, rng);
  batch.attr = random_attrs(b, gw.attr_layout(), rng);
  float last_loss = 0.0f;
  const Timing t = time_repeated(settings, [&] {
    optimiser.zero_grad();
    const models::GwLosses l = models::gw_losses(gw, batch, config.coefficients);
    l.total.backward();
    optimiser.step();
    last_loss = l.total.item();
  });
  if (!std::isfinite(last_loss)) throw std::runtime_error("bench gw: loss is not finite");
  // A step reads one batch of each of M, U_v and U_attr; samples/s counts the batch size
  // (a "sample" is one index of each set), so steps/s = samples/s / batch.
  out["gw_ss_train_samples_per_s"] = double(b) / t.best_s;
  out["gw_ss_train_steps_per_s"] = 1.0 / t.best_s;
  out["gw_ss_train_median_s"] = t.median_s;
  out["gw_ss_batch"] = b;
  out["gw_ss_parameters"] = gw.parameter_count();
}

// Multiply-adds per image of the Factory VAE's convs, conv-transposes and linear layers in
// one forward pass (models/vae.cpp: encoder w/8..w channels halving 128 -> 8, decoder
// max(8, (w/2) >> k) channels doubling 8 -> 128, then a k3 conv to RGB).
double factory_vae_macs(int width, int latent) {
  auto dec_channels = [&](int k) { return double(std::max(8, (width / 2) >> k)); };
  double macs = vae_encoder_macs(width, 128, latent) + latent * dec_channels(0) * 64.0;
  int side = 8;
  for (int i = 0; i < 4; ++i, side *= 2)
    macs += double(side) * side * dec_channels(i) * dec_channels(i + 1) * 16.0;  // input side
  return macs + double(side) * side * 3.0 * dec_channels(4) * 9.0;
}

// One Adam step of the beta-VAE loss on random images; the batch is the standard preset's
// Factory batch (32), not --batch, so the numbers are those of the pipeline's VAE stage.
void bench_factory_vae_train(int width, const BenchSettings& settings, nlohmann::json& out) {
  constexpr int64_t kBatch = 32;
  models::VaeConfig config = models::vae_preset("factory", "cpu");
  config.width = width;
  const models::VaeModel vae(config, 3);
  nn::AdamOptions adam;
  adam.lr = config.lr;
  nn::Adam optimiser(vae.module().parameters(), adam);
  Rng rng(13);
  const nn::Tensor images = nn::Tensor::uniform({kBatch, 3, 128, 128}, 0.0f, 1.0f, rng);
  float last_loss = 0.0f;
  const Timing t = time_repeated(settings, [&] {
    optimiser.zero_grad();
    const models::VaeLosses l = models::vae_loss(vae, images, rng);
    l.total.backward();
    optimiser.step();
    last_loss = l.total.item();
  });
  if (!std::isfinite(last_loss)) throw std::runtime_error("bench factory vae: loss is not finite");
  const std::string key = "vae_factory_w" + std::to_string(width) + "_train_";
  const double flops = 3.0 * 2.0 * factory_vae_macs(width, vae.latent_dim()) * double(kBatch);
  out[key + "samples_per_s"] = double(kBatch) / t.best_s;
  out[key + "median_s"] = t.median_s;
  out[key + "gflops"] = flops / t.best_s / 1e9;
  out[key + "gflop_per_step"] = flops / 1e9;
}

const BenchCaseRegistrar gw_case({"gw_ss", "Simple Shapes GW (cpu preset) train step, 4 losses",
                                  20, bench_gw_train});
const BenchCaseRegistrar factory_vae_case(
    {"vae_factory", "Factory VAE (128x128) train step at width 16 and 32, batch 32", 21,
     [](const BenchSettings& s, nlohmann::json& o) {
       for (const int width : {16, 32}) bench_factory_vae_train(width, s, o);
     }});

}  // namespace
}  // namespace gwrl::cli
