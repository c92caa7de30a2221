// The linear probe of VAE latents: ridge recovers a known linear map, the probe reaches
// near-zero error where the latent holds the attributes linearly and the constant baseline
// on noise, circular errors wrap (hue at 359 vs 1 degrees, table rotation modulo 180), and
// the result is deterministic and written into the VAE's eval.json.
// GCC 12 reports false -Wmaybe-uninitialized inside Eigen's AVX-512 GEMM kernels.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "models/latent_probe.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "common/temp_dir.h"
#include "envs/factory_env.h"
#include "models/image_batch.h"
#include "models/model_config.h"
#include "models/model_report.h"
#include "test_data.h"
#include "util/rng.h"

namespace gwrl::models {
namespace {

using nn::Tensor;
constexpr double kPi = std::numbers::pi;

Eigen::MatrixXd random_matrix(Rng& rng, int64_t rows, int64_t cols) {
  Eigen::MatrixXd m(rows, cols);
  for (int64_t i = 0; i < rows; ++i)
    for (int64_t j = 0; j < cols; ++j) m(i, j) = rng.normal();
  return m;
}

Tensor to_tensor(const Eigen::MatrixXd& m) {
  Tensor t({m.rows(), m.cols()});
  for (int64_t i = 0; i < m.rows(); ++i)
    for (int64_t j = 0; j < m.cols(); ++j) t[i * m.cols() + j] = float(m(i, j));
  return t;
}

// Factory attribute vectors of n random states ([n, 10]) and, as the "features" a perfect
// latent would hold linearly, the attributes plus (cos 2t, sin 2t) of the table and its
// position in the robot's frame ([n, 14]).
struct FactoryRows {
  Eigen::MatrixXd attrs, features;
};
FactoryRows factory_rows(Rng& rng, int64_t n) {
  FactoryRows r{Eigen::MatrixXd(n, 10), Eigen::MatrixXd(n, 14)};
  for (int64_t i = 0; i < n; ++i) {
    envs::factory::State s;
    s.robot_x = rng.uniform(-3.7f, 3.7f);
    s.robot_y = rng.uniform(-3.7f, 3.7f);
    s.robot_heading = rng.uniform(0.0f, 2.0f * float(kPi));
    s.table_x = rng.uniform(-3.0f, 3.0f);
    s.table_y = rng.uniform(-3.0f, 3.0f);
    s.table_rotation = rng.uniform(0.0f, float(kPi));
    s.table_hue = rng.uniform();
    float a[10];
    envs::FactoryEnv::encode(s, a);
    for (int k = 0; k < 10; ++k) r.attrs(i, k) = r.features(i, k) = a[k];
    r.features(i, 10) = std::cos(2.0 * s.table_rotation);
    r.features(i, 11) = std::sin(2.0 * s.table_rotation);
    // The table in the robot's frame: ahead, left.
    const double dx = s.table_x - s.robot_x, dy = s.table_y - s.robot_y;
    r.features(i, 12) = std::cos(s.robot_heading) * dx + std::sin(s.robot_heading) * dy;
    r.features(i, 13) = -std::sin(s.robot_heading) * dx + std::cos(s.robot_heading) * dy;
  }
  return r;
}

// Latents that mix the features linearly with random weights, plus `noise_dims` extra
// dimensions of pure noise.
Eigen::MatrixXd mixed_latents(Rng& rng, const Eigen::MatrixXd& features, int noise_dims) {
  const Eigen::MatrixXd mix = random_matrix(rng, features.cols(), features.cols() + noise_dims);
  Eigen::MatrixXd z = features * mix;
  z.rightCols(noise_dims) = random_matrix(rng, features.rows(), noise_dims);
  return z;
}

TEST(Ridge, RecoversKnownLinearMap) {
  Rng rng(1);
  const Eigen::MatrixXd x = random_matrix(rng, 500, 6) * 3.0, a = random_matrix(rng, 6, 3);
  Eigen::MatrixXd y = x * a;
  y.rowwise() += Eigen::RowVector3d(0.5, -2.0, 7.0);
  const RidgeModel m = fit_ridge(x, y, 1e-9);
  const Eigen::MatrixXd x2 = random_matrix(rng, 50, 6);
  Eigen::MatrixXd y2 = x2 * a;
  y2.rowwise() += Eigen::RowVector3d(0.5, -2.0, 7.0);
  EXPECT_LT((m.predict(x2) - y2).cwiseAbs().maxCoeff(), 1e-5);
  // A large penalty shrinks towards the mean of y.
  const RidgeModel flat = fit_ridge(x, y, 1e6);
  EXPECT_LT((flat.predict(x2).rowwise() - y.colwise().mean()).cwiseAbs().maxCoeff(), 0.01);
}

TEST(LinearProbe, FactoryLinearLatentGivesNearZeroError) {
  Rng rng(2);
  const FactoryRows train = factory_rows(rng, 3000), test = factory_rows(rng, 500);
  Rng mix_rng(3);
  const Eigen::MatrixXd mix = random_matrix(mix_rng, 14, 18);
  const Metrics m =
      linear_probe(EnvKind::kFactory, to_tensor(train.features * mix), to_tensor(train.attrs),
                   to_tensor(test.features * mix), to_tensor(test.attrs));
  for (const char* k : {"table_x_m", "table_y_m", "table_pos_m", "robot_pos_m", "table_ahead_m",
                        "table_left_m", "table_view_pos_m"}) {
    EXPECT_LT(metric(m, std::string("probe/") + k), 1e-3) << k;
    EXPECT_GT(metric(m, std::string("probe_constant/") + k), 1.0) << k;
  }
  for (const char* k : {"table_rotation_deg", "hue_deg", "robot_heading_deg"})
    EXPECT_LT(metric(m, std::string("probe/") + k), 0.05) << k;
  // A constant guess of a uniform angle is off by a quarter of its period on average.
  EXPECT_NEAR(metric(m, "probe_constant/hue_deg"), 90.0, 8.0);
  EXPECT_NEAR(metric(m, "probe_constant/robot_heading_deg"), 90.0, 8.0);
  EXPECT_NEAR(metric(m, "probe_constant/table_rotation_deg"), 45.0, 4.0);
  EXPECT_EQ(metric(m, "probe_items/train"), 3000.0);
  EXPECT_EQ(metric(m, "probe_items/test"), 500.0);
}

// The ideal view-based code reads everything the camera shows (robot pose, the table in the
// robot's frame, its relative rotation, hue) but not the table's world position, which
// needs products of heading and offset.
TEST(LinearProbe, ViewFactorsBoundTheWorldPositionOfTheTable) {
  Rng rng(5);
  const FactoryRows train = factory_rows(rng, 3000), test = factory_rows(rng, 500);
  const Tensor train_attrs = to_tensor(train.attrs), test_attrs = to_tensor(test.attrs);
  const Tensor train_f = view_factors(EnvKind::kFactory, train_attrs);  // [3000, 10]
  ASSERT_EQ(train_f.dim(1), 10);
  const Metrics m = linear_probe(EnvKind::kFactory, train_f, train_attrs,
                                 view_factors(EnvKind::kFactory, test_attrs), test_attrs);
  for (const char* k : {"robot_pos_m", "table_view_pos_m"})
    EXPECT_LT(metric(m, std::string("probe/") + k), 1e-3) << k;
  for (const char* k : {"hue_deg", "robot_heading_deg"})
    EXPECT_LT(metric(m, std::string("probe/") + k), 0.05) << k;
  EXPECT_GT(metric(m, "probe/table_pos_m"), 0.5 * metric(m, "probe_constant/table_pos_m"));
  // Simple Shapes' attribute vector is its own ideal code.
  const Tensor shapes({2, 11}, 0.5f);
  EXPECT_EQ(view_factors(EnvKind::kSimpleShapes, shapes).dim(1), 11);
  EXPECT_THROW(view_factors(EnvKind::kFactory, shapes), std::invalid_argument);
}

TEST(LinearProbe, NoiseLatentGivesTheConstantBaseline) {
  Rng rng(4);
  const FactoryRows train = factory_rows(rng, 3000), test = factory_rows(rng, 1000);
  const Metrics m = linear_probe(EnvKind::kFactory, to_tensor(random_matrix(rng, 3000, 10)),
                                 to_tensor(train.attrs), to_tensor(random_matrix(rng, 1000, 10)),
                                 to_tensor(test.attrs));
  for (const auto& g : probe_groups(EnvKind::kFactory))
    for (const auto& k : g.metrics) {
      const double probe = metric(m, "probe/" + k), constant = metric(m, "probe_constant/" + k);
      EXPECT_NEAR(probe, constant, 0.05 * constant) << k;
    }
}

TEST(LinearProbe, SimpleShapesLinearLatentGivesExactClassesAndNearZeroErrors) {
  Rng rng(5);
  auto rows = [&](int64_t n) {
    Eigen::MatrixXd a(n, 11);
    for (int64_t i = 0; i < n; ++i) {
      const int c = int(rng.next_u64() % 3);
      for (int k = 0; k < 3; ++k) a(i, k) = k == c ? 1.0 : 0.0;
      const double t = rng.uniform(0.0f, 2.0f * float(kPi));
      for (int k = 3; k < 6; ++k) a(i, k) = rng.uniform(-1.0f, 1.0f);
      a(i, 6) = std::cos(t), a(i, 7) = std::sin(t);
      for (int k = 8; k < 11; ++k) a(i, k) = rng.uniform(-1.0f, 1.0f);
    }
    return a;
  };
  const Eigen::MatrixXd train = rows(2000), test = rows(300);
  Rng mix_rng(6);
  const Eigen::MatrixXd mix = random_matrix(mix_rng, 11, 12);
  const Metrics m = linear_probe(EnvKind::kSimpleShapes, to_tensor(train * mix), to_tensor(train),
                                 to_tensor(test * mix), to_tensor(test));
  EXPECT_EQ(metric(m, "probe/class_accuracy"), 1.0);
  EXPECT_LT(metric(m, "probe_constant/class_accuracy"), 0.45);
  for (const std::string k : {"x_px", "y_px", "size_px", "colour_255"})  // float32 rounding only
    EXPECT_LT(metric(m, "probe/" + k), 1e-4 * metric(m, "probe_constant/" + k)) << k;
  EXPECT_LT(metric(m, "probe/rotation_deg"), 0.05);
}

TEST(LinearProbe, CircularErrorsWrapAround) {
  auto group = [](EnvKind kind, const std::string& name) {
    for (const auto& g : probe_groups(kind))
      if (g.name == name) return g;
    throw std::runtime_error("no group " + name);
  };
  auto deg = [](double d) { return d * kPi / 180.0; };
  const ProbeGroup hue = group(EnvKind::kFactory, "hue");
  const double truth[2] = {std::cos(deg(359)), std::sin(deg(359))};
  const double pred[2] = {0.3 * std::cos(deg(1)), 0.3 * std::sin(deg(1))};  // length is ignored
  double out = 0;
  hue.score(pred, truth, &out);
  EXPECT_NEAR(out, 2.0, 1e-9);
  const double opposite[2] = {std::cos(deg(179)), std::sin(deg(179))};
  hue.score(opposite, truth, &out);
  EXPECT_NEAR(out, 180.0, 1e-9);
  // The table rotation goes through its own encoding: 1 and 179 degrees are 2 apart.
  const ProbeGroup rot = group(EnvKind::kFactory, "table_rotation");
  float a1[10] = {}, a179[10] = {}, a90[10] = {};
  a1[6] = std::cos(float(deg(1))), a1[7] = std::sin(float(deg(1)));
  a179[6] = std::cos(float(deg(179))), a179[7] = std::sin(float(deg(179)));
  a90[6] = 0.0f, a90[7] = 1.0f;
  double t1[2], t179[2], t90[2];
  rot.encode(a1, t1);
  rot.encode(a179, t179);
  rot.encode(a90, t90);
  rot.score(t179, t1, &out);
  EXPECT_NEAR(out, 2.0, 1e-4);
  rot.score(t90, t1, &out);
  EXPECT_NEAR(out, 89.0, 1e-4);
}

TEST(LinearProbe, IsDeterministic) {
  Rng rng(7);
  const FactoryRows train = factory_rows(rng, 1000), test = factory_rows(rng, 200);
  const Tensor ztr = to_tensor(mixed_latents(rng, train.features, 3));
  const Tensor zte = to_tensor(mixed_latents(rng, test.features, 3));
  const Metrics a =
      linear_probe(EnvKind::kFactory, ztr, to_tensor(train.attrs), zte, to_tensor(test.attrs));
  const Metrics b =
      linear_probe(EnvKind::kFactory, ztr, to_tensor(train.attrs), zte, to_tensor(test.attrs));
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].first, b[i].first);
    EXPECT_EQ(a[i].second, b[i].second) << a[i].first;  // bit-identical
  }
}

TEST(LinearProbe, RefusesBadShapes) {
  const Tensor z({40, 4}, 0.0f), a({40, 10}, 0.0f), a_ss({40, 11}, 0.0f);
  EXPECT_THROW(linear_probe(EnvKind::kSimpleShapes, z, a, z, a), std::invalid_argument);
  EXPECT_THROW(linear_probe(EnvKind::kFactory, z, a, Tensor({5, 3}, 0.0f), Tensor({5, 10}, 0.0f)),
               std::invalid_argument);
  EXPECT_THROW(linear_probe(EnvKind::kFactory, Tensor({4, 4}, 0.0f), Tensor({4, 10}, 0.0f), z, a),
               std::invalid_argument);
  EXPECT_NO_THROW(linear_probe(EnvKind::kSimpleShapes, z, a_ss, z, a_ss));
}

TEST(ProbeVae, CachedLatentsAndEncodingAgreeAndReachEvalJson) {
  const auto& data = testing::tiny_shapes_dataset();
  VaeConfig c = default_vae_config("simple-shapes");
  c.width = 16;
  const VaeModel vae(c, 1);
  const std::vector<int64_t> items = evaluation_items(data, 40);
  const Metrics encoded = probe_vae(vae, data, items);
  const Tensor latents = vae.encode_mean(gather_images(data, [&] {
    std::vector<int64_t> all(size_t(data.size()));
    for (size_t i = 0; i < all.size(); ++i) all[i] = int64_t(i);
    return all;
  }()));
  const Metrics cached = probe_vae(vae, data, items, &latents);
  ASSERT_EQ(encoded.size(), cached.size());
  for (size_t i = 0; i < encoded.size(); ++i)
    EXPECT_NEAR(encoded[i].second, cached[i].second, 1e-4) << encoded[i].first;
  EXPECT_EQ(metric(encoded, "probe_items/train"), 256.0);
  EXPECT_EQ(metric(encoded, "probe_items/test"), 40.0);
  EXPECT_EQ(metric(encoded, "probe_items/test_not_visible"), 0.0);

  const gwrl::test::TempDir dir("probe_report");
  const Metrics m = write_vae_report(vae, data, items, dir.str(), &latents);
  const auto j = read_json_file(dir.str() + "/eval.json");
  EXPECT_TRUE(j.contains("probe/class_accuracy"));
  EXPECT_TRUE(j.contains("probe_constant/colour_255"));
  EXPECT_DOUBLE_EQ(j.at("probe/x_px").get<double>(), metric(cached, "probe/x_px"));
  EXPECT_DOUBLE_EQ(metric(m, "probe/x_px"), metric(cached, "probe/x_px"));
}

}  // namespace
}  // namespace gwrl::models
