// Pictures (traversal grid layout, middle column = the unchanged latent), image/tensor
// conversion, and the evaluation metrics on hand-made inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <numbers>

#include "common/temp_dir.h"
#include "models/evaluation.h"
#include "models/image_batch.h"
#include "models/model_config.h"
#include "models/model_report.h"
#include "models/pictures.h"
#include "test_data.h"

namespace gwrl::models {
namespace {

using nn::Tensor;

VaeConfig tiny_vae() {
  VaeConfig c = default_vae_config("simple-shapes");
  c.width = 16;
  return c;
}

TEST(ImageBatch, RoundTripsBytes) {
  const auto& data = testing::tiny_shapes_dataset();
  const std::vector<int64_t> idx = {2, 9};
  const Tensor t = gather_images(data, idx);
  ASSERT_EQ(t.shape(), (nn::Shape{2, 3, 32, 32}));
  const Image back = tensor_to_image(t, 1);
  EXPECT_EQ(back.rgb, std::vector<uint8_t>(data.image(9), data.image(9) + 32 * 32 * 3));
  // Channel-major: pixel (x=3, y=4) green of image 0.
  EXPECT_FLOAT_EQ(t[1 * 1024 + 4 * 32 + 3], data.image(2)[(4 * 32 + 3) * 3 + 1] / 255.0f);
}

TEST(Pictures, TraversalGridLayout) {
  const auto& data = testing::tiny_shapes_dataset();
  const VaeModel vae(tiny_vae(), 1);
  const std::vector<float> offsets = default_traversal_offsets();
  ASSERT_EQ(offsets.size(), 9u);
  EXPECT_EQ(offsets[4], 0.0f);
  const int scale = 2;
  const Image grid = vae_traversal(vae, data.image(0), offsets, scale);
  const int tile = 32 * scale;
  EXPECT_EQ(grid.width, 9 * (tile + 1) + 1);
  EXPECT_EQ(grid.height, 12 * (tile + 1) + 1);
  // Every row's middle tile is the decoded, unchanged latent of the input.
  const Image middle = upscale(
      tensor_to_image(vae.decode(vae.encode_mean(images_to_tensor(data.image(0), 1, 32))), 0),
      scale);
  for (int row = 0; row < 12; ++row) {
    const int ox = 1 + 4 * (tile + 1), oy = 1 + row * (tile + 1);
    for (int y = 0; y < tile; ++y)
      for (int x = 0; x < tile; ++x)
        for (int ch = 0; ch < 3; ++ch)
          ASSERT_NEAR(grid.pixel(ox + x, oy + y)[ch], middle.pixel(x, y)[ch], 1) << row;
  }
  const std::vector<float> even = {-1, 0, 1, 2};
  EXPECT_THROW(vae_traversal(vae, data.image(0), even, 1), std::invalid_argument);
}

TEST(Pictures, ReconstructionAndTranslationGrids) {
  const auto& data = testing::tiny_shapes_dataset();
  const VaeModel vae(tiny_vae(), 1);
  const std::vector<int64_t> items = {0, 1, 2, 3, 4};
  const Image rec = reconstruction_grid(vae, data, items, 4, 1);
  EXPECT_EQ(rec.width, 4 * 33 + 1);
  EXPECT_EQ(rec.height, 4 * 33 + 1);  // two (original, reconstruction) row pairs
  GwConfig c = default_gw_config("simple-shapes", GwVariant::kGw, Regime::kFull);
  c.hidden = 8;
  c.layers = 1;
  const GwModel gw(c, 12, 1);
  const Tensor latents = vae.encode_mean(gather_images(data, std::vector<int64_t>{0, 1, 2, 3, 4}));
  const Image tr = gw_translation_picture(gw, vae, latents, data, items, 1);
  EXPECT_EQ(tr.width, 3 * 34 + 2);
  EXPECT_EQ(tr.height, 5 * 34 + 2);
}

TEST(Pictures, RenderableAttributesAreOneHotAndClamped) {
  const AttrLayout l{3, 2};
  const std::vector<float> decoded = {0.2f, 0.5f, 0.3f, 1.4f, -0.3f};
  EXPECT_EQ(renderable_attributes(decoded, l), (std::vector<float>{0, 1, 0, 1.0f, -0.3f}));
}

TEST(Evaluation, AttributeErrorsInEnvironmentUnits) {
  // Two Simple Shapes items; the prediction is off by 0.1 in x (0.9 px), 0.2 in size
  // (0.7 px), 90 degrees in rotation, 0.2 in red (25.5 / 3 per channel), and the class of
  // item 1 is wrong.
  Tensor target({2, 11}, 0.0f), pred({2, 11}, 0.0f);
  for (int i = 0; i < 2; ++i) {
    target[i * 11 + 0] = 1;
    pred[i * 11 + (i == 0 ? 0 : 2)] = 1;
    target[i * 11 + 6] = 1;  // cos 0
    pred[i * 11 + 7] = 1;    // sin 90
    pred[i * 11 + 3] = 0.1f;
    pred[i * 11 + 5] = 0.2f;
    pred[i * 11 + 8] = 0.2f;
  }
  Metrics m;
  add_attribute_errors(m, "t", EnvKind::kSimpleShapes, pred, target);
  EXPECT_DOUBLE_EQ(metric(m, "t/class_accuracy"), 0.5);
  EXPECT_NEAR(metric(m, "t/x_px"), 0.9, 1e-5);
  EXPECT_NEAR(metric(m, "t/y_px"), 0.0, 1e-6);
  EXPECT_NEAR(metric(m, "t/size_px"), 0.7, 1e-5);
  EXPECT_NEAR(metric(m, "t/rotation_deg"), 90.0, 1e-4);
  EXPECT_NEAR(metric(m, "t/colour_255"), 25.5 / 3.0, 1e-4);
  EXPECT_THROW(metric(m, "t/nothing"), std::out_of_range);
}

TEST(Evaluation, FactoryPositionsInMetres) {
  Tensor target({1, 10}, 0.0f), pred({1, 10}, 0.0f);
  target[2] = target[6] = target[8] = 1;  // cos = 1 for the three angles
  pred[2] = pred[6] = pred[8] = 1;
  pred[0] = 0.3f;  // 1.2 m in x
  pred[1] = 0.4f;  // 1.6 m in y -> 2 m
  Metrics m;
  add_attribute_errors(m, "f", EnvKind::kFactory, pred, target);
  EXPECT_NEAR(metric(m, "f/robot_pos_m"), 2.0, 1e-5);
  EXPECT_NEAR(metric(m, "f/table_pos_m"), 0.0, 1e-6);
  EXPECT_NEAR(metric(m, "f/hue_deg"), 0.0, 1e-4);
}

// The table looks the same after a half turn, so its rotation error folds at 90 degrees;
// the robot's heading and the hue do not.
TEST(Evaluation, FactoryTableRotationErrorIsModuloHalfTurn) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  Tensor target({1, 10}, 0.0f), pred({1, 10}, 0.0f);
  auto set_angle = [](Tensor& t, int k, double deg) {
    t[k] = float(std::cos(deg * kDeg));
    t[k + 1] = float(std::sin(deg * kDeg));
  };
  set_angle(target, 2, 5), set_angle(pred, 2, 175);  // heading: 170 deg apart
  set_angle(target, 6, 5), set_angle(pred, 6, 175);  // table: 10 deg apart modulo 180
  set_angle(target, 8, 5), set_angle(pred, 8, 175);  // hue: 170 deg apart
  Metrics m;
  add_attribute_errors(m, "f", EnvKind::kFactory, pred, target);
  EXPECT_NEAR(metric(m, "f/robot_heading_deg"), 170.0, 1e-3);
  EXPECT_NEAR(metric(m, "f/table_rotation_deg"), 10.0, 1e-3);
  EXPECT_NEAR(metric(m, "f/hue_deg"), 170.0, 1e-3);
}

TEST(Evaluation, AlignmentCosineAndRetrieval) {
  Rng rng(3);
  const Tensor z = Tensor::randn({200, 12}, rng);
  Metrics same;
  add_alignment(same, "a", z, z);
  EXPECT_NEAR(metric(same, "a/cosine"), 1.0, 1e-6);
  EXPECT_DOUBLE_EQ(metric(same, "a/top1_retrieval"), 1.0);
  const Tensor unrelated = Tensor::randn({200, 12}, rng);
  Metrics diff;
  add_alignment(diff, "a", z, unrelated);
  EXPECT_LT(metric(diff, "a/top1_retrieval"), 0.1);
  EXPECT_LT(std::abs(metric(diff, "a/cosine")), 0.15);
}

TEST(Evaluation, GwAndVaeMetricsOnHeldOut) {
  const auto& data = testing::tiny_shapes_dataset();
  const VaeModel vae(tiny_vae(), 1);
  const std::vector<int64_t> items = evaluation_items(data, 20);
  ASSERT_EQ(items.size(), 20u);
  EXPECT_EQ(items[0], 256);  // the held-out split starts after the training items
  const Metrics mv = evaluate_vae(vae, data, items);
  EXPECT_GT(metric(mv, "vae/recon_mse"), 0.0);
  GwConfig c = default_gw_config("simple-shapes", GwVariant::kGw, Regime::kFull);
  c.hidden = 8;
  c.layers = 1;
  const GwModel gw(c, 12, 1);
  Tensor latents({data.size(), 12}, 0.1f);
  const Metrics mg = evaluate_gw(gw, vae, latents, data, items);
  for (const char* name : {"tr_v_to_attr/class_accuracy", "tr_v_to_attr/x_px",
                           "tr_attr_to_v/latent_mse", "tr_attr_to_v/image_mse", "dcy_v/latent_mse",
                           "cy_attr/class_accuracy", "align/cosine", "align/top1_retrieval"}) {
    EXPECT_TRUE(std::isfinite(metric(mg, name))) << name;
  }
}

// A model's directory gets eval.json holding exactly the metrics returned, plus its
// pictures, whether `gwrl train` or a pipeline stage asks.
TEST(ModelReport, WritesEvalAndPictures) {
  const auto& data = testing::tiny_shapes_dataset();
  const VaeModel vae(tiny_vae(), 1);
  const std::vector<int64_t> items = evaluation_items(data, 20);
  const gwrl::test::TempDir dir("models_report");
  const Metrics mv = write_vae_report(vae, data, items, dir.str());
  EXPECT_GT(metric(mv, "vae/recon_mse"), 0.0);
  EXPECT_EQ(read_json_file(dir.str() + "/eval.json"), metrics_json(mv));
  EXPECT_TRUE(std::filesystem::exists(dir.path / "traversal.png"));
  EXPECT_TRUE(std::filesystem::exists(dir.path / "reconstructions.png"));
  GwConfig c = default_gw_config("simple-shapes", GwVariant::kGw, Regime::kFull);
  c.hidden = 8;
  c.layers = 1;
  const GwModel gw(c, 12, 1);
  Tensor latents({data.size(), 12}, 0.1f);
  const Metrics mg = write_gw_report(gw, vae, latents, data, items, dir.str());
  EXPECT_TRUE(std::isfinite(metric(mg, "align/cosine")));
  EXPECT_EQ(read_json_file(dir.str() + "/eval.json"), metrics_json(mg));
  EXPECT_TRUE(std::filesystem::exists(dir.path / "translations.png"));
}

// A translation from a view without the table cannot know where it is: the GW's report
// scores only the held-out items whose object shows and counts the others.
TEST(ModelReport, GwScoresOnlyItemsWhoseObjectShows) {
  const gwrl::test::TempDir dir("models_report_oov");
  envs::DatasetSpec spec{32, 32, 1.0, 3, 2};
  spec.out_of_view = 0.5;
  envs::generate_dataset(*envs::make_env("factory"), spec, dir.str() + "/data", false);
  const envs::Dataset data(dir.str() + "/data");
  const std::vector<int64_t> items = evaluation_items(data, 32);
  const std::vector<int64_t> shown = visible_items(data, items);
  ASSERT_GT(shown.size(), 0u);
  ASSERT_LT(shown.size(), items.size());
  VaeConfig vc = default_vae_config("factory");
  vc.width = 8;
  const VaeModel vae(vc, 1);
  GwConfig c = default_gw_config("factory", GwVariant::kGw, Regime::kFull);
  c.hidden = 8;
  c.layers = 1;
  const GwModel gw(c, vae.latent_dim(), 1);
  Tensor latents({data.size(), vae.latent_dim()}, 0.1f);
  const Metrics report = write_gw_report(gw, vae, latents, data, items, dir.str());
  EXPECT_EQ(metric(report, "eval_items/not_visible"), double(items.size() - shown.size()));
  for (const auto& [name, value] : evaluate_gw(gw, vae, latents, data, shown))
    EXPECT_EQ(metric(report, name), value) << name;
}

}  // namespace
}  // namespace gwrl::models
