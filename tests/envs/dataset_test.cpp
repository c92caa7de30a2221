// The dataset file: generation, index sets for the full and low regimes, reading back
// through mmap, determinism, and refusal of damaged files.
#include "envs/dataset.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <utility>

#include "common/temp_dir.h"
#include "envs/simple_shapes.h"

namespace gwrl::envs {
namespace {

namespace fs = std::filesystem;

std::string read_all(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

TEST(Dataset, LowRegimeSplits) {
  const DatasetSplits s = make_dataset_splits({1000, 50, 0.01, 3});
  ASSERT_EQ(s.u_v.size(), 1000u);
  EXPECT_EQ(s.u_v, s.u_attr);  // every training item is available to both modalities
  for (int64_t i = 0; i < 1000; ++i) EXPECT_EQ(s.u_v[size_t(i)], i);
  ASSERT_EQ(s.paired.size(), 10u);
  EXPECT_TRUE(std::is_sorted(s.paired.begin(), s.paired.end()));
  EXPECT_EQ(std::set<int64_t>(s.paired.begin(), s.paired.end()).size(), 10u);
  for (int64_t i : s.paired) EXPECT_TRUE(i >= 0 && i < 1000);
  ASSERT_EQ(s.held_out.size(), 50u);
  EXPECT_EQ(s.held_out.front(), 1000);
  EXPECT_EQ(s.held_out.back(), 1049);
  EXPECT_NE(make_dataset_splits({1000, 50, 0.01, 4}).paired, s.paired);
  EXPECT_EQ(make_dataset_splits({1000, 0, 1.0, 3}).paired, s.u_v);  // full regime: M = U
  EXPECT_THROW(make_dataset_splits({0, 0, 1.0, 0}), std::invalid_argument);
  EXPECT_THROW(make_dataset_splits({10, 0, 1.5, 0}), std::invalid_argument);
}

TEST(Dataset, WriteAndReadBack) {
  test::TempDir dir("dataset_test");
  SimpleShapesEnv env;
  generate_dataset(env, {200, 20, 0.1, 5}, dir.str(), false);
  EXPECT_TRUE(fs::exists(dir.path / kDatasetMetaFile));
  EXPECT_TRUE(fs::exists(dir.path / kDatasetContactSheet));
  const Dataset ds(dir.str());
  EXPECT_EQ(ds.env_name(), "simple-shapes");
  EXPECT_EQ(ds.version(), kDatasetVersion);
  EXPECT_EQ(ds.size(), 220);
  EXPECT_EQ(ds.train_size(), 200);
  EXPECT_EQ(ds.image_size(), 32);
  EXPECT_EQ(ds.attr_dim(), 11);
  EXPECT_EQ(ds.state_dim(), 8);
  EXPECT_EQ(ds.seed(), 5u);
  EXPECT_DOUBLE_EQ(ds.paired_fraction(), 0.1);
  EXPECT_EQ(ds.state_names(), env.state_names());
  const DatasetSplits s = make_dataset_splits({200, 20, 0.1, 5});
  EXPECT_TRUE(std::equal(ds.u_v().begin(), ds.u_v().end(), s.u_v.begin(), s.u_v.end()));
  EXPECT_TRUE(std::equal(ds.u_attr().begin(), ds.u_attr().end(), s.u_attr.begin(), s.u_attr.end()));
  EXPECT_TRUE(std::equal(ds.paired().begin(), ds.paired().end(), s.paired.begin(), s.paired.end()));
  EXPECT_TRUE(
      std::equal(ds.held_out().begin(), ds.held_out().end(), s.held_out.begin(), s.held_out.end()));
  EXPECT_EQ(ds.paired().size(), 20u);
  // Item i is what sample_dataset_item draws from Rng(mix_seed(seed, i)).
  for (int64_t i : {int64_t(0), int64_t(57), int64_t(219)}) {
    Rng rng(mix_seed(5, uint64_t(i)));
    float attr[11];
    std::vector<uint8_t> img(32 * 32 * 3);
    std::vector<float> state;
    env.sample_dataset_item(rng, attr, img.data(), &state);
    EXPECT_EQ(std::memcmp(ds.attr(i), attr, sizeof(attr)), 0) << i;
    EXPECT_EQ(std::memcmp(ds.image(i), img.data(), img.size()), 0) << i;
    EXPECT_EQ(std::memcmp(ds.state(i), state.data(), state.size() * sizeof(float)), 0) << i;
    // The image is the rendering of the stored attributes.
    std::vector<uint8_t> again(img.size());
    env.render_attributes(std::span<const float>(ds.attr(i), 11), again.data());
    int diff = 0;
    for (size_t k = 0; k < img.size(); ++k) diff = std::max(diff, std::abs(again[k] - img[k]));
    EXPECT_LE(diff, 1);
  }
  // Batches: NCHW floats in [0, 1], in the order asked for.
  const std::vector<int64_t> batch = {5, 2, 219};
  std::vector<float> imgs(batch.size() * 3 * 32 * 32), attrs(batch.size() * 11);
  ds.gather_images(batch, imgs.data());
  ds.gather_attrs(batch, attrs.data());
  for (size_t b = 0; b < batch.size(); ++b) {
    const uint8_t* src = ds.image(batch[b]);
    for (int c = 0; c < 3; ++c)
      for (int p = 0; p < 32 * 32; p += 97)
        EXPECT_FLOAT_EQ(imgs[(b * 3 + size_t(c)) * 1024 + size_t(p)], src[p * 3 + c] / 255.0f);
    for (int k = 0; k < 11; ++k) EXPECT_EQ(attrs[b * 11 + size_t(k)], ds.attr(batch[b])[k]);
  }
  EXPECT_THROW(ds.gather_attrs(std::vector<int64_t>{300}, attrs.data()), std::out_of_range);
  EXPECT_THROW(ds.image(220), std::out_of_range);
  EXPECT_THROW(ds.attr(-1), std::out_of_range);
  Dataset moved = Dataset(dir.str());
  EXPECT_EQ(moved.size(), 220);
  // Moves hand the mapping over whole: the moved-to dataset reads the same bytes, and
  // assigning over a dataset releases its own mapping without touching the new one.
  Dataset second(std::move(moved));
  EXPECT_EQ(std::memcmp(second.image(219), ds.image(219), 32 * 32 * 3), 0);
  Dataset third(dir.str());
  third = std::move(second);
  EXPECT_EQ(third.size(), 220);
  EXPECT_EQ(third.state_names(), env.state_names());
  EXPECT_EQ(std::memcmp(third.attr(57), ds.attr(57), 11 * sizeof(float)), 0);
  EXPECT_EQ(third.u_v().size(), 200u);
}

TEST(Dataset, DeterministicForASeedWhateverTheThreads) {
  test::TempDir a("dataset_test"), b("dataset_test"), c("dataset_test");
  SimpleShapesEnv env;
  generate_dataset(env, {300, 10, 0.5, 9, 1}, a.str(), false);
  generate_dataset(env, {300, 10, 0.5, 9, 2}, b.str(), false);
  generate_dataset(env, {300, 10, 0.5, 10, 1}, c.str(), false);
  const std::string fa = read_all(a.str() + "/" + kDatasetFile);
  EXPECT_EQ(fa, read_all(b.str() + "/" + kDatasetFile));
  EXPECT_NE(fa, read_all(c.str() + "/" + kDatasetFile));
}

// out_of_view draws that share of items with the object out of view (Factory), from each
// item's own stream; Simple Shapes, whose shape is always drawn, refuses it.
TEST(Dataset, OutOfViewItemsShowNoObject) {
  test::TempDir dir("dataset_test");
  const auto factory = make_env("factory");
  DatasetSpec spec{64, 0, 1.0, 4, 2};
  spec.out_of_view = 0.5;
  generate_dataset(*factory, spec, dir.str(), false);
  const Dataset ds(dir.str());
  int hidden = 0;
  for (int64_t i = 0; i < ds.size(); ++i)
    hidden += factory->object_visible({ds.state(i), size_t(ds.state_dim())}) ? 0 : 1;
  EXPECT_GT(hidden, 16);
  EXPECT_LT(hidden, 48);
  SimpleShapesEnv shapes;
  spec.out_of_view = 0.1;
  EXPECT_THROW(generate_dataset(shapes, spec, dir.str() + "/s", false), std::invalid_argument);
}

// How the pipeline cancels a dataset stage: the progress callback throws, the workers stop
// before the end, and the exception reaches the caller.
TEST(Dataset, ProgressCallbackCanStopGeneration) {
  test::TempDir dir("dataset_test");
  SimpleShapesEnv env;
  struct Stop {};
  std::vector<double> seen;
  EXPECT_THROW(generate_dataset(env, {20000, 0, 1.0, 1, 2}, dir.str(), false,
                                [&](double f) {
                                  seen.push_back(f);
                                  throw Stop{};
                                }),
               Stop);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_LT(seen[0], 1.0);
  EXPECT_FALSE(fs::exists(dir.path / kDatasetMetaFile));  // never finished
  // Without a stop it reports fractions in [0, 1] and finishes.
  seen.clear();
  generate_dataset(env, {2000, 0, 1.0, 1}, dir.str(), false, [&](double f) { seen.push_back(f); });
  for (double f : seen) EXPECT_TRUE(f >= 0 && f <= 1) << f;
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_EQ(Dataset(dir.str()).size(), 2000);
}

TEST(Dataset, RefusesDamagedFiles) {
  test::TempDir dir("dataset_test");
  SimpleShapesEnv env;
  EXPECT_THROW(Dataset(dir.str()), std::runtime_error);  // nothing there
  generate_dataset(env, {50, 0, 1.0, 1}, dir.str(), false);
  const std::string file = dir.str() + "/" + kDatasetFile;
  const std::string good = read_all(file);
  auto write = [&](const std::string& bytes) {
    std::ofstream f(file, std::ios::binary | std::ios::trunc);
    f << bytes;
  };
  std::string bad = good;
  bad[0] = 'X';
  write(bad);
  EXPECT_THROW(Dataset(dir.str()), std::runtime_error);
  bad = good;
  bad[8] = 9;  // version
  write(bad);
  EXPECT_THROW(Dataset(dir.str()), std::runtime_error);
  write(good.substr(0, good.size() - 64));
  EXPECT_THROW(Dataset(dir.str()), std::runtime_error);
  write(good);
  EXPECT_NO_THROW(Dataset(dir.str()));
}

}  // namespace
}  // namespace gwrl::envs
