// Observation encoders: names, compatibility of representations, and the model-based
// encoders against direct calls of the models.
#include "rl/observation.h"

#include <gtest/gtest.h>

#include <cstring>

#include "envs/env.h"
#include "models/gw.h"
#include "models/image_batch.h"
#include "models/vae.h"

namespace gwrl::rl {
namespace {

TEST(Repr, NamesAndTransferCompatibility) {
  EXPECT_EQ(repr_names().size(), 10u);
  EXPECT_EQ(parse_repr("gw_nocycle_v").model, "gw_nocycle");
  EXPECT_EQ(parse_repr("gw_nocycle_v").modality, "v");
  EXPECT_THROW(parse_repr("gw_x"), std::invalid_argument);
  EXPECT_TRUE(same_representation_space(parse_repr("gw_attr"), parse_repr("gw_v")));
  EXPECT_TRUE(same_representation_space(parse_repr("avae_v"), parse_repr("avae_attr")));
  EXPECT_FALSE(same_representation_space(parse_repr("gw_attr"), parse_repr("clip_v")));
  EXPECT_FALSE(same_representation_space(parse_repr("attr"), parse_repr("v")));
  EXPECT_TRUE(same_representation_space(parse_repr("v"), parse_repr("v")));
}

TEST(Repr, ActingRepresentationFromEachModality) {
  EXPECT_EQ(other_modality("attr"), "v");
  EXPECT_EQ(other_modality("v"), "attr");
  EXPECT_THROW(other_modality("audio"), std::invalid_argument);
  EXPECT_EQ(acting_repr("gw_attr", "v"), "gw_v");
  EXPECT_EQ(acting_repr("avae_v", "attr"), "avae_attr");
  EXPECT_EQ(acting_repr("clip_v", "v"), "clip_v");
  EXPECT_EQ(acting_repr("attr", "attr"), "attr");
  EXPECT_THROW(acting_repr("attr", "v"), std::invalid_argument);
  EXPECT_THROW(acting_repr("v", "attr"), std::invalid_argument);
  EXPECT_THROW(acting_repr("gw_v", "audio"), std::invalid_argument);
}

TEST(ObservationEncoder, MissingModelFilesAreNamed) {
  auto env = envs::make_env("simple-shapes");
  try {
    make_observation_encoder("gw_v", *env, {});
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("--vae"), std::string::npos) << e.what();
  }
  EXPECT_THROW(make_observation_encoder("v", *env, {"/nonexistent/vae.gwck", "", false}),
               std::runtime_error);
}

TEST(ObservationEncoder, GwEncodersMatchTheModels) {
  auto env = envs::make_env("simple-shapes");
  env->set_render(true);
  ModelPaths untrained;
  untrained.allow_untrained = true;
  // Both modalities' encoders on one load of the models, as the eval, robust and live
  // paths build them.
  const std::shared_ptr<const LoadedModels> loaded = load_models("gw_v", *env, untrained);
  auto gw_attr = make_observation_encoder_on("gw_attr", *env, loaded);
  auto gw_v = make_observation_encoder_on("gw_v", *env, loaded);
  EXPECT_EQ(gw_attr->models(), loaded.get());
  EXPECT_EQ(gw_v->models(), loaded.get());
  auto v = make_observation_encoder("v", *env, untrained);
  EXPECT_NE(v->models(), loaded.get());
  EXPECT_EQ(gw_attr->dim(), 12);
  EXPECT_EQ(gw_v->dim(), 12);
  EXPECT_EQ(v->dim(), 12);
  EXPECT_TRUE(gw_v->needs_image());
  EXPECT_FALSE(gw_attr->needs_image());
  std::vector<envs::Observation> obs;
  for (int i = 0; i < 3; ++i) obs.push_back(env->reset(100 + i));
  std::vector<const envs::Observation*> ptrs{&obs[0], &obs[1], &obs[2]};
  std::vector<float> a(36), b(36), c(36), one(12);
  gw_attr->encode(ptrs.data(), 3, a.data());
  gw_v->encode(ptrs.data(), 3, b.data());
  v->encode(ptrs.data(), 3, c.data());
  // Freshly initialised models are deterministic (init seed 0): rebuild them directly.
  const models::VaeModel vae(models::vae_preset("simple-shapes", "cpu"));
  const models::GwModel gw(
      models::gw_preset("simple-shapes", "cpu", models::GwVariant::kGw, models::Regime::kFull),
      vae.latent_dim());
  nn::Tensor attrs({3, 11});
  for (int i = 0; i < 3; ++i)
    std::memcpy(attrs.data() + i * 11, obs[i].attr.data(), 11 * sizeof(float));
  const nn::Tensor za = gw.encode(models::Modality::kAttr, attrs);
  std::vector<const uint8_t*> imgs{obs[0].image.data(), obs[1].image.data(), obs[2].image.data()};
  const nn::Tensor mean = vae.encode_mean(models::images_to_tensor(imgs, 32));
  const nn::Tensor zv = gw.encode(models::Modality::kV, mean);
  for (int k = 0; k < 36; ++k) {
    EXPECT_FLOAT_EQ(a[k], za[k]);
    EXPECT_FLOAT_EQ(b[k], zv[k]);
    EXPECT_FLOAT_EQ(c[k], mean[k]);
    EXPECT_LE(std::abs(a[k]), 1.0f);  // tanh GW state
  }
  // Batch of one gives the same rows.
  gw_v->encode(&ptrs[1], 1, one.data());
  for (int k = 0; k < 12; ++k) EXPECT_NEAR(one[k], b[12 + k], 1e-5);
  // Images are required for *_v.
  envs::Observation no_image = obs[0];
  no_image.image.clear();
  const envs::Observation* p = &no_image;
  EXPECT_THROW(gw_v->encode(&p, 1, one.data()), std::runtime_error);
}

TEST(ObservationEncoder, LoadedModelsServeOnlyTheirRepresentation) {
  auto env = envs::make_env("simple-shapes");
  ModelPaths untrained;
  untrained.allow_untrained = true;
  const auto gw = load_models("gw_attr", *env, untrained);
  EXPECT_THROW(make_observation_encoder_on("clip_v", *env, gw), std::invalid_argument);
  EXPECT_THROW(make_observation_encoder_on("avae_attr", *env, gw), std::invalid_argument);
  EXPECT_THROW(make_observation_encoder_on("v", *env, gw), std::invalid_argument);
  EXPECT_THROW(make_observation_encoder_on("gw_v", *env, std::shared_ptr<const LoadedModels>()),
               std::invalid_argument);
  EXPECT_EQ(load_models("attr", *env, untrained), nullptr);
  EXPECT_EQ(make_observation_encoder_on("attr", *env, gw)->models(), nullptr);
  const auto avae = load_models("avae_v", *env, untrained);
  EXPECT_EQ(make_observation_encoder_on("avae_attr", *env, avae)->models(), avae.get());
}

}  // namespace
}  // namespace gwrl::rl
