// Failing-sensor evaluation (rl/sensor.h): the settings' limits equal the plain in-modality
// and cross-modal evaluations exactly, draws are deterministic from the episode seed and
// independent of batching, the fused state is the mean of the two encodings, and dead and
// noisy readings are what they claim.
#include "rl/sensor.h"

#include <gtest/gtest.h>

#include "rl/evaluation.h"

namespace gwrl::rl {
namespace {

struct Fixture {
  std::unique_ptr<envs::Env> env = envs::make_env("simple-shapes");
  ModelPaths untrained{"", "", true};
  // The AVAE: a fresh GW's encoders end in zero-initialised layers, so its two codes agree.
  std::unique_ptr<ObservationEncoder> attr = make_observation_encoder("avae_attr", *env, untrained);
  std::unique_ptr<ObservationEncoder> v = make_observation_encoder("avae_v", *env, untrained);
  Rng init{3};
  // Random weights (not saturating the box), so the fresh policy's actions follow its features.
  ActorCriticPolicy policy = [&] {
    ActorCriticPolicy p(attr->dim(), env->action_space(), ppo_defaults().policy, init);
    for (float& w : p.params()) w = init.normal(0.0f, 0.2f);
    return p;
  }();
  EvalOptions options = [] {
    EvalOptions o;
    o.episodes = 6;
    o.seed = 11;
    o.parallel_episodes = 4;  // two batches, the second of two episodes
    o.deterministic = true;   // argmax: the fresh policy's actions follow its features
    return o;
  }();

  // Fresh models' codes hardly depend on their input, so the exact limits are checked on
  // the raw attributes, whose other modality is a dead sensor (zeros).
  std::unique_ptr<ObservationEncoder> raw = make_observation_encoder("attr", *env, {});
  ActorCriticPolicy raw_policy{raw->dim(), env->action_space(), ppo_defaults().policy, init};

  std::vector<double> returns(ObservationEncoder& trained, ObservationEncoder* other,
                              SensorSetting s, double level, const EvalOptions& o) {
    SensorModel m(trained, other, {s, level});
    return evaluate_policy(trained.dim() == raw->dim() ? raw_policy : policy, *env, m, o).returns;
  }
  std::vector<double> returns(SensorSetting s, double level) {
    return returns(*raw, nullptr, s, level, options);
  }
  std::vector<double> plain(ObservationEncoder& e) {
    return evaluate_policy(e.dim() == raw->dim() ? raw_policy : policy, *env, e, options).returns;
  }
};

TEST(Sensor, LimitsEqualInModalityAndCrossModalExactly) {
  Fixture f;
  const std::vector<double> in = f.plain(*f.raw);
  SensorModel dead(*f.raw, nullptr, {SensorSetting::kCrossModal, 0});
  const std::vector<double> cross = evaluate_policy(f.raw_policy, *f.env, dead, f.options).returns;
  ASSERT_NE(in, cross);  // the policy does act on what it reads
  const int max = f.env->max_steps();
  EXPECT_EQ(f.returns(SensorSetting::kInModality, 0), in);
  EXPECT_EQ(f.returns(SensorSetting::kCrossModal, 0), cross);
  EXPECT_EQ(f.returns(SensorSetting::kFlicker, 0), in);
  EXPECT_EQ(f.returns(SensorSetting::kFlicker, 1), cross);
  EXPECT_EQ(f.returns(SensorSetting::kSwitch, 0), cross);
  EXPECT_EQ(f.returns(SensorSetting::kSwitch, max), in);
  EXPECT_EQ(f.returns(SensorSetting::kSwitchBack, 0), in);
  EXPECT_EQ(f.returns(SensorSetting::kSwitchBack, max), cross);
  EXPECT_EQ(f.returns(SensorSetting::kNoise, 0), in);
  // Two encoders: the fused limits, and a switch on the image-trained side.
  const auto fused = f.returns(*f.attr, f.v.get(), SensorSetting::kFused, 0.5, f.options);
  EXPECT_EQ(f.returns(*f.attr, f.v.get(), SensorSetting::kFusedCut, max, f.options), fused);
  EXPECT_EQ(f.returns(*f.attr, f.v.get(), SensorSetting::kFusedCut, 0, f.options), f.plain(*f.v));
  EXPECT_EQ(f.returns(*f.v, f.attr.get(), SensorSetting::kSwitch, 0, f.options), f.plain(*f.attr));
}

TEST(Sensor, InBetweenSettingsDifferAndAreDeterministic) {
  Fixture f;
  const std::vector<double> in = f.plain(*f.raw);
  for (auto [s, level] : {std::pair{SensorSetting::kFlicker, 0.5},
                          {SensorSetting::kNoise, 0.3},
                          {SensorSetting::kSwitch, 3.0}}) {
    SCOPED_TRACE((SensorCondition{s, level}.label()));
    const std::vector<double> a = f.returns(s, level);
    EXPECT_NE(a, in);
    EXPECT_EQ(f.returns(s, level), a);
    EvalOptions other_seed = f.options;
    other_seed.seed = 12;
    EXPECT_NE(f.returns(*f.raw, nullptr, s, level, other_seed), a);
  }
}

TEST(Sensor, SourcesPerStepAndTheFusedState) {
  Fixture f;
  f.env->set_render(true);
  std::vector<envs::Observation> obs;
  for (int i = 0; i < 3; ++i) obs.push_back(f.env->reset(40 + i));
  const std::vector<const envs::Observation*> p{&obs[0], &obs[1], &obs[2]};
  const int d = f.attr->dim();
  std::vector<float> ea(size_t(3 * d)), ev(size_t(3 * d)), out(size_t(3 * d));
  f.attr->encode(p.data(), 3, ea.data());
  f.v->encode(p.data(), 3, ev.data());
  Rng r0(1), r1(2), r2(3);
  std::vector<Rng*> rngs{&r0, &r1, &r2};

  SensorModel fused(*f.attr, f.v.get(), {SensorSetting::kFused, 0.5});
  const int steps0[3] = {0, 0, 0};
  fused.features(p.data(), steps0, rngs.data(), 3, out.data());  // [3, d]
  for (int k = 0; k < 3 * d; ++k) EXPECT_FLOAT_EQ(out[k], 0.5f * ea[k] + 0.5f * ev[k]);
  EXPECT_EQ(fused.source(0), "fused");

  // switch@5: steps 4, 5, 6 read attr, v, v.
  SensorModel sw(*f.attr, f.v.get(), {SensorSetting::kSwitch, 5});
  const int steps[3] = {4, 5, 6};
  sw.features(p.data(), steps, rngs.data(), 3, out.data());
  EXPECT_EQ(sw.source(0), "attr");
  EXPECT_EQ(sw.source(1), "v");
  EXPECT_EQ(sw.source(2), "v");
  for (int k = 0; k < d; ++k) {  // rows encoded in smaller batches: equal to rounding
    EXPECT_NEAR(out[k], ea[k], 1e-5);
    EXPECT_NEAR(out[d + k], ev[d + k], 1e-5);
    EXPECT_NEAR(out[2 * d + k], ev[2 * d + k], 1e-5);
  }

  // Flicker p: the other modality on about p of the steps.
  SensorModel fl(*f.attr, f.v.get(), {SensorSetting::kFlicker, 0.25});
  int other = 0;
  for (int t = 0; t < 400; ++t) {
    fl.features(p.data(), steps0, rngs.data(), 1, out.data());
    other += fl.source(0) == "v";
  }
  EXPECT_NEAR(other / 400.0, 0.25, 0.06);

  // Fusing needs two modalities of one model.
  auto unimodal = make_observation_encoder("attr", *f.env, {});
  EXPECT_THROW(SensorModel(*unimodal, nullptr, {SensorSetting::kFused, 0.5}),
               std::invalid_argument);
  auto clip_v = make_observation_encoder("clip_v", *f.env, f.untrained);
  EXPECT_THROW(SensorModel(*f.attr, clip_v.get(), {}), std::invalid_argument);
}

// With a render callback the observations may come without images: the callback is called
// for exactly the slots whose source reads an image, and the features are those of fully
// rendered observations, bit for bit.
TEST(Sensor, ImagesAreRenderedOnlyWhereRead) {
  Fixture f;
  f.env->set_render(true);
  constexpr int n = 6;
  std::vector<envs::Observation> full, bare;
  for (int i = 0; i < n; ++i) full.push_back(f.env->reset(60 + i));
  bare = full;
  for (auto& o : bare) o.image.clear();
  std::vector<const envs::Observation*> pf;
  for (auto& o : full) pf.push_back(&o);
  const int steps[n] = {0, 3, 5, 8, 20, 40};
  auto v_unimodal = make_observation_encoder("v", *f.env, f.untrained);
  struct Pair {
    ObservationEncoder* trained;
    ObservationEncoder* other;
  };
  const Pair pairs[] = {{f.attr.get(), f.v.get()},
                        {f.v.get(), f.attr.get()},
                        {v_unimodal.get(), nullptr},
                        {f.raw.get(), nullptr}};
  const SensorCondition conditions[] = {
      {SensorSetting::kInModality, 0}, {SensorSetting::kCrossModal, 0},
      {SensorSetting::kSwitch, 6},     {SensorSetting::kSwitchBack, 6},
      {SensorSetting::kFlicker, 0.5},  {SensorSetting::kNoise, 0.1},
      {SensorSetting::kFused, 0.5},    {SensorSetting::kFusedCut, 6},
      {SensorSetting::kBlind, 0}};
  int skipped = 0;
  for (const Pair& pair : pairs)
    for (const SensorCondition& c : conditions) {
      if (needs_two_encoders(c.setting) && !pair.other) continue;
      SCOPED_TRACE(pair.trained->spec().name + " " + c.label());
      const int d = pair.trained->dim();
      std::vector<float> expected(size_t(n * d)), lazy(size_t(n * d));
      std::vector<Rng> r1, r2;
      for (int i = 0; i < n; ++i) r1.emplace_back(100 + i);
      r2 = r1;
      std::vector<Rng*> p1, p2;
      for (int i = 0; i < n; ++i) {
        p1.push_back(&r1[size_t(i)]);
        p2.push_back(&r2[size_t(i)]);
      }
      SensorModel eager(*pair.trained, pair.other, c), on_demand(*pair.trained, pair.other, c);
      eager.features(pf.data(), steps, p1.data(), n, expected.data());
      std::vector<int> rendered;
      std::vector<envs::Observation> obs = bare;
      std::vector<const envs::Observation*> po;
      for (auto& o : obs) po.push_back(&o);
      on_demand.features(po.data(), steps, p2.data(), n, lazy.data(), [&](int i) {
        rendered.push_back(i);
        obs[size_t(i)].image = full[size_t(i)].image;
      });
      EXPECT_EQ(lazy, expected);
      std::vector<int> reads;
      for (int i = 0; i < n; ++i) {
        const std::string& src = eager.source(i);
        EXPECT_EQ(on_demand.source(i), src);
        if (src == "v" || src == "fused" || (src == "none" && pair.trained->needs_image()))
          reads.push_back(i);
      }
      EXPECT_EQ(rendered, reads);
      skipped += n - int(rendered.size());
    }
  EXPECT_GT(skipped, 0);
}

// Evaluation renders an image only when the sensors read it, and gets the image the step
// would have rendered: the same returns as a traced evaluation, which renders every step.
TEST(Sensor, OnDemandImagesGiveTheReturnsOfRenderingEveryStep) {
  Fixture f;
  auto v_unimodal = make_observation_encoder("v", *f.env, f.untrained);
  // Large weights: a fresh VAE's codes move little with the image, and must still steer
  // the argmax for a wrong image to show in the returns.
  Rng init(8);
  ActorCriticPolicy v_policy(v_unimodal->dim(), f.env->action_space(), ppo_defaults().policy, init);
  for (float& w : v_policy.params()) w = init.normal(0.0f, 50.0f);
  EvalOptions traced = f.options;
  int traced_steps = 0;
  traced.on_step = [&](const StepRecord& r) {
    EXPECT_FALSE(r.obs->image.empty());
    ++traced_steps;
  };
  for (const SensorCondition& c :
       {SensorCondition{SensorSetting::kInModality, 0}, SensorCondition{SensorSetting::kSwitch, 4},
        SensorCondition{SensorSetting::kFlicker, 0.5},
        SensorCondition{SensorSetting::kNoise, 0.2}}) {
    SCOPED_TRACE(c.label());
    SensorModel m(*v_unimodal, nullptr, c);
    const auto lazy = evaluate_policy(v_policy, *f.env, m, f.options).returns;
    EXPECT_EQ(evaluate_policy(v_policy, *f.env, m, traced).returns, lazy);
    SensorModel gw(*f.attr, f.v.get(), c);
    EXPECT_EQ(evaluate_policy(f.policy, *f.env, gw, traced).returns,
              evaluate_policy(f.policy, *f.env, gw, f.options).returns);
  }
  EXPECT_GT(traced_steps, 0);
  // The image does steer this policy, so a wrong image would show in its returns.
  SensorModel blind(*v_unimodal, nullptr, {SensorSetting::kBlind, 0});
  SensorModel seeing(*v_unimodal, nullptr, {});
  EXPECT_NE(evaluate_policy(v_policy, *f.env, blind, f.options).returns,
            evaluate_policy(v_policy, *f.env, seeing, f.options).returns);
}

TEST(Sensor, DeadAndNoisyReadings) {
  Fixture f;
  f.env->set_render(true);
  const envs::Observation o = f.env->reset(5);
  const envs::Observation dead_attr = dead_sensor(o, "attr"), dead_v = dead_sensor(o, "v");
  for (float a : dead_attr.attr) EXPECT_EQ(a, 0.0f);
  EXPECT_EQ(dead_attr.image, o.image);
  for (uint8_t px : dead_v.image) EXPECT_EQ(px, 0);
  EXPECT_EQ(dead_v.attr, o.attr);

  Rng rng(9);
  const envs::Observation na = with_noise(o, "attr", 0.1, rng);
  double sq = 0;
  for (size_t i = 0; i < o.attr.size(); ++i) sq += std::pow(na.attr[i] - o.attr[i], 2);
  EXPECT_GT(sq, 0);
  EXPECT_LT(std::sqrt(sq / double(o.attr.size())), 0.3);
  EXPECT_EQ(na.image, o.image);
  const envs::Observation nv = with_noise(o, "v", 0.1, rng);
  double diff = 0;
  int mid = 0;  // pixels far from 0 and 255, where clipping is rare
  for (size_t i = 0; i < o.image.size(); ++i)
    if (o.image[i] >= 64 && o.image[i] <= 191) {
      diff += std::abs(int(nv.image[i]) - int(o.image[i]));
      ++mid;
    }
  ASSERT_GT(mid, 50);
  EXPECT_NEAR(diff / mid, 255 * 0.1 * 0.8, 4);  // E|N(0, s)| = 0.8 s, in pixel units
  EXPECT_EQ(nv.attr, o.attr);

  // A unimodal policy's other modality is a dead sensor: zeros through its own encoder.
  auto attr = make_observation_encoder("attr", *f.env, {});
  SensorModel cut(*attr, nullptr, {SensorSetting::kCrossModal, 0});
  const envs::Observation* p = &o;
  const int step = 0;
  Rng* r = &rng;
  std::vector<float> out(size_t(attr->dim()), 1.0f);
  cut.features(&p, &step, &r, 1, out.data());
  for (float x : out) EXPECT_EQ(x, 0.0f);
  EXPECT_EQ(cut.source(0), "none");
}

// A live episode is evaluation episode 0 of its seed; its sensors can change mid-episode.
TEST(Sensor, LiveEpisodeSensorsChangeFromTheCurrentFrame) {
  Fixture f;
  EvalOptions one = f.options;
  one.episodes = 1;
  auto play = [&](int cut_at, SensorSetting after) {
    LiveEpisode live(f.policy, *f.env,
                     std::make_unique<SensorModel>(*f.attr, f.v.get(), SensorCondition{}), one.seed,
                     one.deterministic);
    EXPECT_EQ(live.frame().source, "attr");
    while (!live.done()) {
      if (live.frame().step == cut_at) {
        live.set_sensors({after, 0});
        EXPECT_EQ(live.frame().source, after == SensorSetting::kBlind ? "none" : "v");
        EXPECT_EQ(live.frame().sensor_condition, sensor_setting_name(after));
      }
      live.step();
    }
    return live.frame().episode_return;
  };
  const double in = evaluate_policy(f.policy, *f.env, *f.attr, one).returns[0];
  const double cross = evaluate_policy(f.policy, *f.env, *f.v, one).returns[0];
  EXPECT_DOUBLE_EQ(play(-1, SensorSetting::kCrossModal), in);
  EXPECT_DOUBLE_EQ(play(0, SensorSetting::kCrossModal), cross);
  EXPECT_DOUBLE_EQ(play(30, SensorSetting::kCrossModal),
                   f.returns(*f.attr, f.v.get(), SensorSetting::kSwitch, 30, one)[0]);
  play(10, SensorSetting::kBlind);
}

TEST(Sensor, NamesAndLabels) {
  EXPECT_EQ(sensor_setting_names().size(), 6u);
  for (const auto& n : sensor_setting_names())
    EXPECT_EQ(sensor_setting_name(parse_sensor_setting(n)), n);
  EXPECT_THROW(parse_sensor_setting("swap"), std::invalid_argument);
  EXPECT_EQ((SensorCondition{SensorSetting::kSwitch, 25}.label()), "switch@25");
  EXPECT_EQ((SensorCondition{SensorSetting::kFlicker, 0.25}.label()), "flicker 0.25");
  EXPECT_EQ((SensorCondition{SensorSetting::kFused, 0.5}.label()), "fused");
}

}  // namespace
}  // namespace gwrl::rl
