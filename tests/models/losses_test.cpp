// Each loss against a value computed by hand on a tiny batch, the GW loss table wiring per
// variant, and gradients through the whole cycle chain (finite differences).
#include <gtest/gtest.h>

#include <cmath>

#include "models/avae.h"
#include "models/gw.h"
#include "models/gw_losses.h"
#include "models/image_batch.h"
#include "models/vae.h"
#include "nn/ops.h"
#include "test_data.h"

namespace gwrl::models {
namespace {

using nn::Tensor;
using nn::Var;

Tensor make(nn::Shape shape, std::vector<float> values) {
  return Tensor::from_data(std::move(shape), values);
}

TEST(GwLossTerms, LatentLossIsMeanSquaredError) {
  const Var p(make({2, 2}, {1, 2, 3, 4})), t(make({2, 2}, {0, 2, 3, 0}));
  EXPECT_FLOAT_EQ(latent_loss(p, t).item(), (1.0f + 16.0f) / 4.0f);
}

TEST(GwLossTerms, AttrLossIsNllPlusMse) {
  const AttrLayout layout{2, 1};
  const Var p(make(
      {2, 3}, {std::log(0.25f), std::log(0.75f), 0.5f, std::log(0.6f), std::log(0.4f), -0.2f}));
  const Var t(make({2, 3}, {1, 0, 0.3f, 0, 1, 0.0f}));
  const double nll = -(std::log(0.25) + std::log(0.4)) / 2.0;
  const double mse = (0.2 * 0.2 + 0.2 * 0.2) / 2.0;
  EXPECT_NEAR(attr_loss(p, t, layout).item(), nll + mse, 1e-6);
  // Factory-like layout: plain MSE over every value.
  const AttrLayout all_continuous{0, 3};
  EXPECT_NEAR(attr_loss(t, Var(Tensor::zeros({2, 3})), all_continuous).item(),
              (1.0 + 0.09 + 1.0) / 6.0, 1e-6);
}

TEST(GwLossTerms, ContrastiveLossIsSymmetricClip) {
  // Normalised: a = (1,0), (0,1); b = (1,1)/sqrt2, (0,-1). Scale 2.
  const Var za(make({2, 2}, {1, 0, 0, 2}));
  const Var zb(make({2, 2}, {1, 1, 0, -3}));
  const double r = 2.0 / std::sqrt(2.0);  // logits [[r, 0], [r, -2]]
  const double row0 = -std::log(std::exp(r) / (std::exp(r) + 1.0));
  const double row1 = -std::log(std::exp(-2.0) / (std::exp(r) + std::exp(-2.0)));
  const double col0 = std::log(2.0);
  const double col1 = -std::log(std::exp(-2.0) / (1.0 + std::exp(-2.0)));
  const double expected = 0.5 * ((row0 + row1) / 2.0 + (col0 + col1) / 2.0);
  EXPECT_NEAR(contrastive_loss(za, zb, 2.0f).item(), expected, 1e-5);
}

GwBatch random_batch(const GwModel& gw, int64_t n, uint64_t seed) {
  Rng rng(seed);
  GwBatch b;
  const AttrLayout l = gw.attr_layout();
  auto attrs = [&] {
    Tensor a({n, l.dim()});
    for (int64_t i = 0; i < n; ++i) {
      const int64_t c = rng.randint(0, l.classes - 1);
      for (int k = 0; k < l.classes; ++k) a[i * l.dim() + k] = k == c ? 1.0f : 0.0f;
      for (int k = l.classes; k < l.dim(); ++k) a[i * l.dim() + k] = rng.uniform(-1, 1);
    }
    return a;
  };
  b.paired_v = Tensor::randn({n, gw.v_dim()}, rng);
  b.paired_attr = attrs();
  b.v = Tensor::randn({n, gw.v_dim()}, rng);
  b.attr = attrs();
  return b;
}

GwConfig tiny_gw_config() {
  GwConfig c = default_gw_config("simple-shapes", GwVariant::kGw, Regime::kFull);
  c.env = "simple-shapes";
  c.hidden = 16;
  c.layers = 2;
  return c;
}

TEST(GwLosses, TermsFollowTheFormulas) {
  const GwModel gw(tiny_gw_config(), 5, 3);
  const GwBatch b = random_batch(gw, 6, 1);
  const GwLosses l = gw_losses(gw, b, GwCoefficients{1, 1, 1, 1}, true);
  const Modality V = Modality::kV, A = Modality::kAttr;
  const AttrLayout lay = gw.attr_layout();
  const Var pv(b.paired_v), pa(b.paired_attr), v(b.v), a(b.attr);
  const double tr = 0.5 * (attr_loss(gw.decode_raw(A, gw.encode(V, pv)), pa, lay).item() +
                           latent_loss(gw.decode_raw(V, gw.encode(A, pa)), pv).item());
  const double cont =
      contrastive_loss(gw.encode(V, pv), gw.encode(A, pa), gw.config().contrastive_scale).item();
  const double dcy = 0.5 * (latent_loss(gw.decode_raw(V, gw.encode(V, v)), v).item() +
                            attr_loss(gw.decode_raw(A, gw.encode(A, a)), a, lay).item());
  const Var v_cycle = gw.decode_raw(V, gw.encode(A, gw.decode(A, gw.encode(V, v))));
  const Var a_cycle = gw.decode_raw(A, gw.encode(V, gw.decode(V, gw.encode(A, a))));
  const double cy = 0.5 * (latent_loss(v_cycle, v).item() + attr_loss(a_cycle, a, lay).item());
  EXPECT_NEAR(l.translation.item(), tr, 1e-6);
  EXPECT_NEAR(l.contrastive.item(), cont, 1e-6);
  EXPECT_NEAR(l.demi_cycle.item(), dcy, 1e-6);
  EXPECT_NEAR(l.cycle.item(), cy, 1e-6);
}

TEST(GwLosses, CoefficientTableAppliedPerVariant) {
  const GwModel gw(tiny_gw_config(), 5, 3);
  const GwBatch b = random_batch(gw, 8, 2);
  const GwLosses all = gw_losses(gw, b, GwCoefficients{1, 1, 1, 1}, true);
  for (auto variant : {GwVariant::kGw, GwVariant::kGwNoCycle, GwVariant::kClip})
    for (auto r : {Regime::kFull, Regime::kLow}) {
      const GwCoefficients k = paper_coefficients(EnvKind::kSimpleShapes, variant, r);
      const GwLosses l = gw_losses(gw, b, k);
      const double expected = k.translation * all.translation.item() +
                              k.contrastive * all.contrastive.item() +
                              k.demi_cycle * all.demi_cycle.item() + k.cycle * all.cycle.item();
      EXPECT_NEAR(l.total.item(), expected, 1e-5) << gw_variant_name(variant);
      EXPECT_EQ(l.translation.defined(), k.translation > 0);
      EXPECT_EQ(l.contrastive.defined(), k.contrastive > 0);
      EXPECT_EQ(l.demi_cycle.defined(), k.demi_cycle > 0);
      EXPECT_EQ(l.cycle.defined(), k.cycle > 0);
    }
}

TEST(GwLosses, ClipOnlyTrainsTheEncoders) {
  const GwModel gw(tiny_gw_config(), 5, 3);
  const GwBatch b = random_batch(gw, 8, 4);
  gw.module().zero_grad();
  gw_losses(gw, b, paper_coefficients(EnvKind::kSimpleShapes, GwVariant::kClip, Regime::kFull))
      .total.backward();
  for (auto& [name, p] : gw.module().named_parameters()) {
    double g = 0;
    if (p->has_grad())
      for (int64_t i = 0; i < p->grad().numel(); ++i) g += std::abs(p->grad()[i]);
    if (name.rfind("encoder", 0) == 0)
      EXPECT_GT(g, 0.0) << name;
    else
      EXPECT_EQ(g, 0.0) << name;
  }
}

// The cycle loss's gradient with respect to an encoder_v weight against central finite
// differences: it only matches if gradients flow through both passes of each chain.
TEST(GwLosses, CycleGradientFlowsThroughTheWholeChain) {
  GwConfig c = tiny_gw_config();
  const GwModel gw(c, 5, 9);
  const GwBatch b = random_batch(gw, 6, 5);
  const GwCoefficients only_cycle{0, 0, 0, 1};
  for (const std::string target : {"encoder_v.0.weight", "decoder_v.0.weight",
                                   "encoder_attr.1.weight", "decoder_attr.2.weight"}) {
    nn::Var* param = nullptr;
    for (auto& [name, p] : gw.module().named_parameters())
      if (name == target) param = p;
    ASSERT_NE(param, nullptr) << target;
    gw.module().zero_grad();
    gw_losses(gw, b, only_cycle).total.backward();
    const int64_t i = 3;
    const float analytic = param->grad()[i];
    const float eps = 1e-2f;
    float& w = param->mutable_value()[i];
    const float w0 = w;
    w = w0 + eps;
    const double up = gw_losses(gw, b, only_cycle).total.item();
    w = w0 - eps;
    const double down = gw_losses(gw, b, only_cycle).total.item();
    w = w0;
    const double numeric = (up - down) / (2.0 * eps);
    EXPECT_NEAR(analytic, numeric, 2e-3 + 0.05 * std::abs(numeric)) << target;
    EXPECT_NE(analytic, 0.0f) << target;
  }
}

VaeConfig tiny_vae_config() {
  VaeConfig c = default_vae_config("simple-shapes");
  c.env = "simple-shapes";
  c.width = 16;
  c.batch_size = 4;
  return c;
}

TEST(VaeLoss, HalfSumOfSquaresPlusBetaKl) {
  const auto& data = testing::tiny_shapes_dataset();
  const VaeModel vae(tiny_vae_config(), 1);
  vae.set_training(false);
  const std::vector<int64_t> idx = {0, 1, 2};
  const Tensor x = gather_images(data, idx);
  Rng noise_a(11), noise_b(11);
  const VaeLosses l = vae_loss(vae, x, noise_a);
  const Posterior q = vae.encode(Var(x));
  const Tensor recon = vae.decode(reparameterise(q, noise_b)).value();
  double sse = 0;
  for (int64_t i = 0; i < x.numel(); ++i) sse += std::pow(double(recon[i]) - x[i], 2);
  double kl = 0;
  const Tensor& mu = q.mean.value();
  const Tensor& lv = q.logvar.value();
  for (int64_t i = 0; i < mu.numel(); ++i)
    kl += 0.5 * (double(mu[i]) * mu[i] + std::exp(double(lv[i])) - 1.0 - lv[i]);
  EXPECT_NEAR(l.recon.item(), 0.5 * sse / 3.0, 1e-3);
  EXPECT_NEAR(l.kl.item(), kl / 3.0, 1e-4);
  EXPECT_NEAR(l.total.item(), 0.5 * sse / 3.0 + 0.1 * kl / 3.0, 1e-3);
}

// Pixel weights [N, 1, H, W] scale each pixel's squared error in every channel.
TEST(VaeLoss, PixelWeightsScaleEachPixelsSquaredError) {
  const auto& data = testing::tiny_shapes_dataset();
  const VaeModel vae(tiny_vae_config(), 1);
  vae.set_training(false);
  const std::vector<int64_t> idx = {0, 1, 2};
  const Tensor x = gather_images(data, idx);
  const int64_t h = x.dim(2), w = x.dim(3);
  Rng wrng(5);
  const Tensor weights = Tensor::uniform({3, 1, h, w}, 1.0f, 5.0f, wrng);
  Rng noise_a(11), noise_b(11);
  const VaeLosses l = vae_loss(vae, x, noise_a, &weights);
  const Tensor recon = vae.decode(reparameterise(vae.encode(Var(x)), noise_b)).value();
  double wsse = 0;
  for (int64_t n = 0; n < 3; ++n)
    for (int64_t c = 0; c < 3; ++c)
      for (int64_t p = 0; p < h * w; ++p) {
        const int64_t i = (n * 3 + c) * h * w + p;
        wsse += weights[n * h * w + p] * std::pow(double(recon[i]) - x[i], 2);
      }
  EXPECT_NEAR(l.recon.item(), 0.5 * wsse / 3.0, 1e-3);
}

// object_weights: 1 + (w - 1) x the table's share of each pixel on Factory items; an
// environment that cannot tell where its object is (Simple Shapes) is refused.
TEST(VaeLoss, ObjectWeightsFollowTheObjectsCoverage) {
  gwrl::test::TempDir dir("factory_weights");
  const auto env = envs::make_env("factory");
  const auto dataset = testing::make_test_dataset("factory", 4, 1, 3, dir.str());
  const envs::Dataset& data = *dataset;
  const std::vector<int64_t> idx = {0, 1, 2};
  const Tensor wt = object_weights(*env, data, idx, 11.0f);
  ASSERT_EQ(wt.shape(), (nn::Shape{3, 1, 128, 128}));
  std::vector<float> cov(128 * 128);
  for (int64_t n = 0; n < 3; ++n) {
    ASSERT_TRUE(env->object_coverage(
        std::span<const float>(data.state(idx[n]), size_t(data.state_dim())), cov.data()));
    int covered = 0;
    for (int64_t p = 0; p < 128 * 128; ++p) {
      EXPECT_FLOAT_EQ(wt[n * 128 * 128 + p], 1.0f + 10.0f * cov[p]);
      covered += cov[p] > 0;
    }
    EXPECT_GT(covered, 0);  // dataset items show the table
  }
  const auto shapes = envs::make_env("simple-shapes");
  EXPECT_THROW(object_weights(*shapes, testing::tiny_shapes_dataset(), idx, 2.0f),
               std::invalid_argument);
}

TEST(AvaeLoss, SumOfTermsWithSymmetricKl) {
  const auto& data = testing::tiny_shapes_dataset();
  AvaeConfig c = default_avae_config("simple-shapes");
  c.width = 16;
  c.attr_hidden = 16;
  c.cross_kl = 0.5f;
  c.attr_recon_weight = 2.0f;
  const AvaeModel m(c, 2);
  m.set_training(false);
  const std::vector<int64_t> idx = {3, 4};
  const Tensor x = gather_images(data, idx), a = gather_attrs(data, idx);
  Rng noise(5);
  const AvaeLosses l = avae_loss(m, x, a, noise);
  const Posterior qv = m.encode(Modality::kV, Var(x)), qa = m.encode(Modality::kAttr, Var(a));
  double sym = 0;
  for (int64_t i = 0; i < qv.mean.numel(); ++i) {
    const double m1 = qv.mean.value()[i], l1 = qv.logvar.value()[i];
    const double m2 = qa.mean.value()[i], l2 = qa.logvar.value()[i];
    sym += 0.5 * (l2 - l1 + (std::exp(l1) + (m1 - m2) * (m1 - m2)) / std::exp(l2) - 1.0);
    sym += 0.5 * (l1 - l2 + (std::exp(l2) + (m1 - m2) * (m1 - m2)) / std::exp(l1) - 1.0);
  }
  EXPECT_NEAR(l.cross_kl.item(), sym / 2.0, 1e-3 * (1.0 + sym));
  const double expected = l.recon_v.item() + l.recon_attr.item() +
                          0.1 * (l.kl_v.item() + l.kl_attr.item()) + 0.5 * l.cross_kl.item();
  EXPECT_NEAR(l.total.item(), expected, 1e-3 * (1.0 + std::abs(expected)));
}

}  // namespace
}  // namespace gwrl::models
