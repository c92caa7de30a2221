// `gwrl bench nn` cases for the representation models' training steps: the Simple Shapes GW
// of the `cpu` preset (docs/design.md section 5: encoders and decoders 128 x 3, the four losses
// with the full-regime coefficients, Adam) on random latents and attribute vectors, and the
// VAEs of models/vae.cpp (docs/design.md section 4): Simple Shapes at widths 64, 256, 1024 and
// Factory (128x128) at 16 to 128. FLOPs are 6 x the multiply-adds the model's own layers
// run (nn::OpTrace), the convention bench/torch_vae.py follows.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "cli/bench_nn.h"
#include "models/gw.h"
#include "models/gw_losses.h"
#include "models/model_config.h"
#include "models/vae.h"
#include "nn/op_trace.h"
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
  const models::GwConfig config =
      models::gw_preset("simple-shapes", "cpu", models::GwVariant::kGw, models::Regime::kFull);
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

// Multiply-adds of one forward pass of the model's conv, conv-transpose and linear layers
// (batch norm, activations and the loss are not counted), from the ops it actually runs.
int64_t traced_forward_macs(const models::VaeModel& vae, const nn::Tensor& images, Rng& rng) {
  nn::OpTrace trace;
  models::vae_loss(vae, images, rng);
  return trace.macs();
}

// One Adam step of the beta-VAE loss (models/vae.cpp, the pipeline's model) on random images,
// with a forward / backward / optimiser split of the timed steps.
void bench_vae_train(const std::string& env, int width, int64_t batch,
                     const BenchSettings& settings, nlohmann::json& out) {
  const bool reset = reset_peak_rss();
  models::VaeConfig config = models::vae_preset(env, "cpu");
  config.width = width;
  const models::VaeModel vae(config, 3);
  nn::AdamOptions adam;
  adam.lr = config.lr;
  nn::Adam optimiser(vae.module().parameters(), adam);
  Rng rng(13);
  const int64_t side = vae.image_size();
  const nn::Tensor images = nn::Tensor::uniform({batch, 3, side, side}, 0.0f, 1.0f, rng);
  const double flops = 3.0 * 2.0 * double(traced_forward_macs(vae, images, rng));  // fwd + 2x bwd
  float last_loss = 0.0f;
  using clock = std::chrono::steady_clock;
  auto seconds = [](clock::time_point a, clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
  };
  std::vector<std::array<double, 3>> phases;  // forward, backward, optimiser per call
  const Timing t = time_repeated(settings, [&] {
    const auto t0 = clock::now();
    optimiser.zero_grad();
    const models::VaeLosses l = models::vae_loss(vae, images, rng);
    const auto t1 = clock::now();
    l.total.backward();
    const auto t2 = clock::now();
    optimiser.step();
    phases.push_back({seconds(t0, t1), seconds(t1, t2), seconds(t2, clock::now())});
    last_loss = l.total.item();
  });
  const std::string tag = (env == "factory" ? "vae_factory_w" : "vae_ss_w") + std::to_string(width);
  if (!std::isfinite(last_loss)) throw std::runtime_error("bench " + tag + ": loss is not finite");
  const std::string key = tag + "_train_";
  out[key + "samples_per_s"] = double(batch) / t.best_s;
  out[key + "gflops"] = flops / t.best_s / 1e9;
  out[key + "median_s"] = t.median_s;
  out[key + "steps_timed"] = t.repetitions;
  out[key + "gflop_per_step"] = flops / 1e9;
  std::array<double, 3> mean_phase{};  // the first call was the warm-up
  for (size_t i = 1; i < phases.size(); ++i)
    for (int k = 0; k < 3; ++k) mean_phase[k] += phases[i][k] / double(phases.size() - 1);
  out[key + "forward_s"] = mean_phase[0];
  out[key + "backward_s"] = mean_phase[1];
  out[key + "optimizer_s"] = mean_phase[2];
  out[tag + "_peak_rss_mib"] = peak_rss_mib();
  if (!reset) out["peak_rss_reset_failed"] = true;  // peaks then include earlier cases
}

const BenchCaseRegistrar gw_case({"gw_ss", "Simple Shapes GW (cpu preset) train step, 4 losses", 20,
                                  bench_gw_train});
// The Simple Shapes VAE at --batch; the Factory VAE at the standard preset's batch (32),
// not --batch, so its numbers are those of the pipeline's VAE stage.
const BenchCaseRegistrar vae64_case({"vae_ss_w64", "Simple Shapes VAE width 64 train step", 10,
                                     [](const BenchSettings& s, nlohmann::json& o) {
                                       bench_vae_train("simple-shapes", 64, s.batch, s, o);
                                     }});
const BenchCaseRegistrar vae256_case({"vae_ss_w256", "Simple Shapes VAE width 256 train step", 11,
                                      [](const BenchSettings& s, nlohmann::json& o) {
                                        bench_vae_train("simple-shapes", 256, s.batch, s, o);
                                      }});
const BenchCaseRegistrar vae1024_case({"vae_ss_w1024",
                                       "Simple Shapes VAE width 1024 (paper) train step", 12,
                                       [](const BenchSettings& s, nlohmann::json& o) {
                                         bench_vae_train("simple-shapes", 1024, s.batch, s, o);
                                       }});
const BenchCaseRegistrar factory_vae_case(
    {"vae_factory", "Factory VAE (128x128) train step at width 16, 32, 64 and 128, batch 32", 21,
     [](const BenchSettings& s, nlohmann::json& o) {
       for (const int width : {16, 32, 64, 128}) bench_vae_train("factory", width, 32, s, o);
     }});

}  // namespace
}  // namespace gwrl::cli
