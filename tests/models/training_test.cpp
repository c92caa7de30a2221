// Trainer smoke runs (finite, decreasing loss), determinism, resume == uninterrupted, and
// a loud failure on NaN.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <map>
#include <thread>

#include "models/avae.h"
#include "models/gw.h"
#include "models/latents.h"
#include "models/model_io.h"
#include "models/vae.h"
#include "nn/checkpoint.h"
#include "nn/optim.h"
#include "nn/threads.h"
#include "test_data.h"

namespace gwrl::models {
namespace {

using nn::Tensor;

// Records "<model>/loss" per step.
struct LossLog {
  std::vector<double> loss;
  MetricsSink sink(const std::string& name) {
    return [this, name](int64_t, std::string_view n, double v) {
      if (n == name) loss.push_back(v);
    };
  }
  double mean(size_t begin, size_t end) const {
    double s = 0;
    for (size_t i = begin; i < end; ++i) s += loss[i];
    return s / double(end - begin);
  }
};

TrainOptions quiet_options(uint64_t seed) {
  TrainOptions o;
  o.seed = seed;
  o.progress = false;
  o.log_every = 1;
  return o;
}

VaeConfig tiny_vae(int64_t steps) {
  VaeConfig c = default_vae_config("simple-shapes");
  c.width = 8;
  c.batch_size = 8;
  c.steps = steps;
  c.lr = 3e-3f;
  return c;
}

GwConfig tiny_gw(GwVariant variant, Regime r, int64_t steps) {
  GwConfig c = gw_preset("simple-shapes", "cpu", variant, r);
  c.hidden = 32;
  c.layers = 2;
  c.batch_size = 32;
  c.steps = steps;
  c.lr = 3e-3f;
  // The plain objective at a constant rate: a ramped objective's total is not comparable
  // across steps, and 60 cosine-annealed steps are too few to recover from the early rise.
  c.lr_schedule = "constant";
  c.cycle_warmup = 0;
  return c;
}

void expect_finite_and_decreasing(const LossLog& log, size_t steps) {
  ASSERT_EQ(log.loss.size(), steps);
  for (double v : log.loss) ASSERT_TRUE(std::isfinite(v));
  EXPECT_LT(log.mean(steps - 5, steps), 0.8 * log.mean(0, 5));
}

TEST(Training, VaeSmokeLossFallsAndIsFinite) {
  const auto& data = testing::tiny_shapes_dataset();
  LossLog log;
  TrainOptions o = quiet_options(1);
  o.metrics = log.sink("vae/loss");
  const VaeModel vae = train_vae(data, tiny_vae(30), o);
  expect_finite_and_decreasing(log, 30);
  const Tensor z = vae.encode_mean(Tensor({2, 3, 32, 32}, 0.5f));
  EXPECT_EQ(z.shape(), (nn::Shape{2, 12}));
}

// Stand-in visual latents that carry the attributes (a fixed random linear map of them),
// so translation and alignment are learnable in a few steps; the VAE path is tested apart.
const Tensor& tiny_latents() {
  static const Tensor latents = [] {
    const auto& data = testing::tiny_shapes_dataset();
    Rng rng(2);
    const Tensor map = Tensor::randn({11, 12}, rng);
    Tensor z({data.size(), 12}, 0.0f);
    for (int64_t i = 0; i < data.size(); ++i)
      for (int k = 0; k < 11; ++k)
        for (int j = 0; j < 12; ++j) z[i * 12 + j] += data.attr(i)[k] * map[k * 12 + j] * 0.5f;
    return z;
  }();
  return latents;
}

TEST(Training, GwSmokeEveryVariantAndRegime) {
  const auto& data = testing::tiny_shapes_dataset();
  for (auto variant : {GwVariant::kGw, GwVariant::kGwNoCycle, GwVariant::kClip})
    for (auto r : {Regime::kFull, Regime::kLow}) {
      LossLog log;
      TrainOptions o = quiet_options(3);
      o.metrics = log.sink("gw/loss");
      const GwModel gw = train_gw(tiny_latents(), data, tiny_gw(variant, r, 60), o);
      SCOPED_TRACE(gw_variant_name(variant) + " " + regime_name(r));
      expect_finite_and_decreasing(log, 60);
      const Tensor z = gw.encode(Modality::kAttr, Tensor({1, 11}, 0.0f));
      ASSERT_EQ(z.shape(), (nn::Shape{1, 12}));
      for (int64_t i = 0; i < z.numel(); ++i) EXPECT_LE(std::abs(z[i]), 1.0f);
    }
}

TEST(Training, AvaeSmoke) {
  const auto& data = testing::tiny_shapes_dataset();
  AvaeConfig c = default_avae_config("simple-shapes");
  c.width = 8;
  c.attr_hidden = 32;
  c.batch_size = 8;
  c.steps = 30;
  c.lr = 3e-3f;
  LossLog log;
  TrainOptions o = quiet_options(4);
  o.metrics = log.sink("avae/loss");
  const AvaeModel m = train_avae(data, Regime::kFull, c, o);
  expect_finite_and_decreasing(log, 30);
  EXPECT_EQ(m.encode_mean(Modality::kAttr, Tensor({3, 11}, 0.0f)).shape(), (nn::Shape{3, 12}));
}

TEST(Training, LowRegimePairsOnePercent) {
  const auto& data = testing::tiny_shapes_dataset();
  const TrainingSets full = training_sets(data, Regime::kFull);
  const TrainingSets low = training_sets(data, Regime::kLow);
  EXPECT_EQ(full.paired.size(), 256u);
  EXPECT_EQ(low.paired.size(), 3u);  // round(0.01 * 256)
  EXPECT_EQ(low.u_v.size(), 256u);
  EXPECT_EQ(low.u_attr.size(), 256u);
}

TEST(Training, SameSeedSameModel) {
  const auto& data = testing::tiny_shapes_dataset();
  const GwConfig c = tiny_gw(GwVariant::kGw, Regime::kFull, 20);
  const GwModel a = train_gw(tiny_latents(), data, c, quiet_options(5));
  const GwModel b = train_gw(tiny_latents(), data, c, quiet_options(5));
  const GwModel other = train_gw(tiny_latents(), data, c, quiet_options(6));
  EXPECT_EQ(module_fingerprint(a.module()), module_fingerprint(b.module()));
  EXPECT_NE(module_fingerprint(a.module()), module_fingerprint(other.module()));
}

// The nn kernels split work by problem shape, never by thread count: a few VAE steps
// (Simple Shapes from the dataset, Factory on random images) and GW steps at the cpu
// preset's size give the same bits with 1, 2 and 3 threads, and with a count that another
// thread keeps changing while they train (as the job runner does: nn::follow_num_threads).
TEST(Training, ThreadCountDoesNotChangeTheModel) {
  const auto& data = testing::tiny_shapes_dataset();
  VaeConfig vc = tiny_vae(3);
  vc.width = 32;
  vc.batch_size = 16;
  GwConfig gc = gw_preset("simple-shapes", "cpu", GwVariant::kGw, Regime::kFull);
  gc.steps = 3;
  const VaeConfig fc = [] {
    VaeConfig c = vae_preset("factory", "cpu");
    c.width = 32;
    return c;
  }();
  Rng image_rng(3);
  const Tensor images = Tensor::uniform({4, 3, 128, 128}, 0.0f, 1.0f, image_rng);
  const int threads = nn::num_threads();
  std::vector<uint64_t> first;
  std::atomic<int> changing{1};
  std::atomic<bool> stop{false};
  std::thread changer([&] {
    for (int i = 0; !stop; ++i) {
      changing = 1 + i % 3;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  });
  for (int t : {1, 2, 3, 0}) {
    if (t > 0)
      nn::set_num_threads(t);
    else
      nn::follow_num_threads(&changing);
    std::vector<uint64_t> got;
    got.push_back(module_fingerprint(train_vae(data, vc, quiet_options(1)).module()));
    got.push_back(
        module_fingerprint(train_gw(tiny_latents(), data, gc, quiet_options(2)).module()));
    const VaeModel factory(fc, 5);
    nn::Adam adam(factory.module().parameters(), nn::AdamOptions{});
    Rng noise(6);
    for (int step = 0; step < 2; ++step) {
      adam.zero_grad();
      vae_loss(factory, images, noise).total.backward();
      adam.step();
    }
    got.push_back(module_fingerprint(factory.module()));
    if (first.empty()) first = got;
    for (size_t i = 0; i < got.size(); ++i)
      EXPECT_EQ(got[i], first[i]) << "threads " << (t ? std::to_string(t) : "changing")
                                  << ", model " << i;
  }
  stop = true;
  changer.join();
  nn::set_num_threads(threads);
}

// tiny_vae(8) trained 3 steps with a checkpoint in a fresh directory, the checkpoint file
// handed to `edit`, then resumed to the end: the fingerprint of the model it ends with.
uint64_t resumed_vae_fingerprint(const std::string& dir_name,
                                 const std::function<void(const std::string&)>& edit) {
  const auto& data = testing::tiny_shapes_dataset();
  gwrl::test::TempDir dir(dir_name);
  TrainOptions o = quiet_options(8);
  o.checkpoint_dir = dir.str();
  o.stop_after = 3;
  train_vae(data, tiny_vae(8), o);
  edit(dir.str() + "/checkpoint.gwck");
  o.stop_after = -1;
  o.resume = true;
  return module_fingerprint(train_vae(data, tiny_vae(8), o).module());
}

TEST(Training, ResumeEqualsUninterrupted) {
  const auto& data = testing::tiny_shapes_dataset();
  {
    GwConfig c = tiny_gw(GwVariant::kGw, Regime::kLow, 30);
    c.lr_schedule = "cosine";  // the schedule and the warm-up are functions of the step
    c.cycle_warmup = 0.5f;
    const GwModel straight = train_gw(tiny_latents(), data, c, quiet_options(7));
    gwrl::test::TempDir dir("models_resume_gw");
    TrainOptions o = quiet_options(7);
    o.checkpoint_dir = dir.str();
    o.checkpoint_every = 10;
    o.stop_after = 17;  // stops after a periodic checkpoint (10) and writes a final one (17)
    train_gw(tiny_latents(), data, c, o);
    o.stop_after = -1;
    o.resume = true;
    const GwModel resumed = train_gw(tiny_latents(), data, c, o);
    EXPECT_EQ(module_fingerprint(straight.module()), module_fingerprint(resumed.module()));
  }
  // Batch-norm running statistics are part of the fingerprint too.
  EXPECT_EQ(module_fingerprint(train_vae(data, tiny_vae(8), quiet_options(8)).module()),
            resumed_vae_fingerprint("models_resume_vae", [](const std::string&) {}));
}

// A VAE checkpoint written before object_weight existed (its stored config lacks the field)
// resumes as the plain-MSE run it was: the stored config is read as a model file's is.
TEST(Training, ResumesAVaeCheckpointFromBeforeObjectWeight) {
  const auto& data = testing::tiny_shapes_dataset();
  bool had_field = false;
  const uint64_t resumed =
      resumed_vae_fingerprint("models_resume_old_vae", [&](const std::string& file) {
        nn::Checkpoint ckpt = nn::load_checkpoint(file);
        nlohmann::json meta = nlohmann::json::parse(ckpt.metadata);
        had_field = meta["config"].erase("object_weight") == 1;
        ckpt.metadata = meta.dump();
        nn::save_checkpoint(file, ckpt);
      });
  EXPECT_TRUE(had_field);
  EXPECT_EQ(module_fingerprint(train_vae(data, tiny_vae(8), quiet_options(8)).module()), resumed);
}

// A run stopped by its metrics sink (a cancelled stage throws from it) checkpoints the step
// it reached first: resumed, it ends as the uninterrupted run, with no step done twice.
TEST(Training, AStopFromTheMetricsSinkCheckpointsWhereItStopped) {
  const auto& data = testing::tiny_shapes_dataset();
  GwConfig c = tiny_gw(GwVariant::kGw, Regime::kLow, 30);
  c.lr_schedule = "cosine";
  const GwModel straight = train_gw(tiny_latents(), data, c, quiet_options(7));
  gwrl::test::TempDir dir("models_stop_gw");
  TrainOptions o = quiet_options(7);
  o.checkpoint_dir = dir.str();
  o.checkpoint_every = 10;
  o.log_every = 5;
  struct Stop {};
  int64_t stopped_at = -1;
  o.metrics = [&](int64_t step, std::string_view, double) {
    if (step == 15 && stopped_at < 0) {
      stopped_at = step;
      throw Stop{};
    }
  };
  EXPECT_THROW(train_gw(tiny_latents(), data, c, o), Stop);
  EXPECT_EQ(stopped_at, 15);
  o.resume = true;
  int64_t first_step = -1;
  o.metrics = [&](int64_t step, std::string_view, double) {
    if (first_step < 0) first_step = step;
  };
  const GwModel resumed = train_gw(tiny_latents(), data, c, o);
  EXPECT_EQ(first_step, 20);  // the resumed run starts at step 15, not at the checkpoint of 10
  EXPECT_EQ(module_fingerprint(straight.module()), module_fingerprint(resumed.module()));
}

TEST(Training, ResumeRefusesAnotherConfig) {
  const auto& data = testing::tiny_shapes_dataset();
  gwrl::test::TempDir dir("models_resume_cfg");
  TrainOptions o = quiet_options(9);
  o.checkpoint_dir = dir.str();
  train_gw(tiny_latents(), data, tiny_gw(GwVariant::kGw, Regime::kFull, 5), o);
  o.resume = true;
  EXPECT_THROW(train_gw(tiny_latents(), data, tiny_gw(GwVariant::kClip, Regime::kFull, 5), o),
               std::runtime_error);
}

// A finished run extended with a larger step budget ends as a straight run that long,
// where nothing depends on the budget (constant rate); a cosine schedule refuses.
TEST(Training, ResumeExtendsAConstantRateRun) {
  const auto& data = testing::tiny_shapes_dataset();
  {
    const VaeModel straight = train_vae(data, tiny_vae(8), quiet_options(4));
    gwrl::test::TempDir dir("models_extend_vae");
    TrainOptions o = quiet_options(4);
    o.checkpoint_dir = dir.str();
    train_vae(data, tiny_vae(5), o);
    o.resume = true;
    LossLog log;
    o.metrics = log.sink("vae/loss");
    const VaeModel extended = train_vae(data, tiny_vae(8), o);
    EXPECT_EQ(log.loss.size(), 3u);  // steps 5..7 only: it continued, not restarted
    EXPECT_EQ(module_fingerprint(straight.module()), module_fingerprint(extended.module()));
    o.metrics = nullptr;
    try {
      train_vae(data, tiny_vae(6), o);  // the checkpoint is at step 8 now
      ADD_FAILURE() << "resuming past the budget did not throw";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("already at step 8"), std::string::npos) << e.what();
    }
  }
  {
    const GwModel straight = train_gw(tiny_latents(), data,
                                      tiny_gw(GwVariant::kGw, Regime::kFull, 12), quiet_options(5));
    gwrl::test::TempDir dir("models_extend_gw");
    TrainOptions o = quiet_options(5);
    o.checkpoint_dir = dir.str();
    train_gw(tiny_latents(), data, tiny_gw(GwVariant::kGw, Regime::kFull, 7), o);
    o.resume = true;
    LossLog log;
    o.metrics = log.sink("gw/loss");
    const GwModel extended =
        train_gw(tiny_latents(), data, tiny_gw(GwVariant::kGw, Regime::kFull, 12), o);
    EXPECT_EQ(log.loss.size(), 5u);
    EXPECT_EQ(module_fingerprint(straight.module()), module_fingerprint(extended.module()));
    o.metrics = nullptr;
    GwConfig cosine = tiny_gw(GwVariant::kGw, Regime::kFull, 12);
    cosine.lr_schedule = "cosine";
    gwrl::test::TempDir dir2("models_extend_gw_cos");
    o.checkpoint_dir = dir2.str();
    o.resume = false;
    cosine.steps = 7;
    train_gw(tiny_latents(), data, cosine, o);
    o.resume = true;
    cosine.steps = 12;
    try {
      train_gw(tiny_latents(), data, cosine, o);
      ADD_FAILURE() << "extending a cosine-schedule run did not throw";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("cannot be extended"), std::string::npos) << e.what();
    }
  }
}

TEST(Training, NanLossStopsTheRun) {
  const auto& data = testing::tiny_shapes_dataset();
  Tensor bad = tiny_latents();
  for (int64_t i = 0; i < bad.numel(); ++i) bad[i] = std::nanf("");
  try {
    train_gw(bad, data, tiny_gw(GwVariant::kGw, Regime::kFull, 5), quiet_options(1));
    FAIL() << "expected TrainingDiverged";
  } catch (const TrainingDiverged& e) {
    EXPECT_NE(std::string(e.what()).find("NaN"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("step 0"), std::string::npos);
  }
  EXPECT_THROW(check_finite("vae", "loss", 3, INFINITY), TrainingDiverged);
  EXPECT_NO_THROW(check_finite("vae", "loss", 3, 1.0));
}

TEST(Training, ModelFilesRoundTrip) {
  const auto& data = testing::tiny_shapes_dataset();
  gwrl::test::TempDir dir("models_files");
  const GwModel gw =
      train_gw(tiny_latents(), data, tiny_gw(GwVariant::kGw, Regime::kFull, 3), quiet_options(1));
  gw.save(dir.str() + "/gw.gwck");
  const GwModel back = GwModel::load(dir.str() + "/gw.gwck");
  EXPECT_EQ(module_fingerprint(gw.module()), module_fingerprint(back.module()));
  EXPECT_EQ(to_json(back.config()), to_json(gw.config()));
  EXPECT_THROW(VaeModel::load(dir.str() + "/gw.gwck"), std::runtime_error);  // wrong kind
  const VaeModel vae(tiny_vae(1), 4);
  vae.save(dir.str() + "/vae.gwck");
  const VaeModel vae_back = VaeModel::load(dir.str() + "/vae.gwck");
  EXPECT_EQ(module_fingerprint(vae.module()), module_fingerprint(vae_back.module()));
}

TEST(Latents, CacheIsReusedAndKeyed) {
  const auto& data = testing::tiny_shapes_dataset();
  gwrl::test::TempDir dir("models_latents");
  const VaeModel vae(tiny_vae(1), 5);
  const std::string path = dir.str() + "/latents.bin";
  const Tensor a = cached_latents(vae, data, path, false);
  EXPECT_EQ(a.shape(), (nn::Shape{data.size(), 12}));
  const Tensor b = load_latents(path, latents_key(vae, data));
  EXPECT_EQ(nn::max_abs_diff(a, b), 0.0f);
  const VaeModel other(tiny_vae(1), 6);
  EXPECT_THROW(load_latents(path, latents_key(other, data)), std::runtime_error);
  const Tensor c = cached_latents(other, data, path, false);  // recomputed, not the stale file
  EXPECT_GT(nn::max_abs_diff(a, c), 0.0f);
}

}  // namespace
}  // namespace gwrl::models
