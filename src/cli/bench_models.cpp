// `gwrl bench nn` case for the Global Workspace: one full training step of the Simple
// Shapes GW of the `cpu` preset (DESIGN.md section 5: encoders and decoders 128 x 3, the four
// losses with the full-regime coefficients, Adam), on random latents and attribute vectors.
#include <cmath>
#include <stdexcept>

#include "cli/bench_nn.h"
#include "models/gw.h"
#include "models/gw_losses.h"
#include "models/model_config.h"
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

const BenchCaseRegistrar gw_case({"gw_ss", "Simple Shapes GW (cpu preset) train step, 4 losses",
                                  20, bench_gw_train});

}  // namespace
}  // namespace gwrl::cli
