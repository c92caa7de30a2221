// Checkpoint round trip (parameters, buffers, optimiser state, metadata) and refusal of
// damaged or mismatched files with a message saying what is wrong.
#include "nn/checkpoint.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "nn/layers.h"
#include "nn/losses.h"

namespace gwrl::nn {
namespace {

struct TinyNet : Module {
  TinyNet(int64_t hidden, Rng& rng)
      : fc(4, hidden, true, rng), bn(hidden), head(hidden, 2, false, rng) {}
  Var forward(const Var& x) { return head.forward(relu(bn.forward(fc.forward(x)))); }
  void children(ChildList& out) override {
    out.emplace_back("fc", &fc);
    out.emplace_back("bn", &bn);
    out.emplace_back("head", &head);
  }
  Linear fc;
  BatchNorm bn;
  Linear head;
};

class CheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/gwrl_ckpt_test_XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    path_ = dir_ + "/model.ckpt";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // A trained-for-one-step net saved at path_.
  void save_trained(TinyNet& net, Adam& opt) {
    Rng rng(3);
    Var x(Tensor::randn({8, 4}, rng));
    Var loss = mse_loss(net.forward(x), Var(Tensor::zeros({8, 2})));
    loss.backward();
    opt.step();
    save_module(path_, net, &opt, R"({"step": 1})");
  }

  std::string read_bytes() {
    std::ifstream in(path_, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  void write_bytes(const std::string& b) { std::ofstream(path_, std::ios::binary) << b; }

  std::string load_error(TinyNet& net) {
    try {
      load_module(path_, net);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  }

  std::string dir_, path_;
};

TEST_F(CheckpointTest, RoundTripRestoresEverything) {
  Rng rng(1);
  TinyNet net(5, rng);
  Adam opt(net.parameters(), {.lr = 0.01f});
  save_trained(net, opt);
  EXPECT_FALSE(std::filesystem::exists(path_ + ".tmp"));

  Rng other(99);
  TinyNet copy(5, other);
  Adam copy_opt(copy.parameters(), {.lr = 0.01f});
  EXPECT_EQ(load_module(path_, copy, &copy_opt), R"({"step": 1})");
  auto a = net.named_parameters(), b = copy.named_parameters();
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].first, b[i].first);
    EXPECT_EQ(max_abs_diff(a[i].second->value(), b[i].second->value()), 0.0f) << a[i].first;
  }
  EXPECT_EQ(max_abs_diff(net.bn.running_mean, copy.bn.running_mean), 0.0f);
  EXPECT_EQ(max_abs_diff(net.bn.running_var, copy.bn.running_var), 0.0f);
  EXPECT_NE(net.bn.running_mean[0], 0.0f);
  auto sa = opt.state(), sb = copy_opt.state();
  ASSERT_EQ(sa.size(), sb.size());
  for (size_t i = 0; i < sa.size(); ++i)
    EXPECT_EQ(max_abs_diff(*sa[i].second, *sb[i].second), 0.0f) << sa[i].first;
  EXPECT_EQ(copy_opt.steps(), 1);

  const Checkpoint ck = load_checkpoint(path_);
  EXPECT_NE(ck.find("fc.weight"), nullptr);
  EXPECT_NE(ck.find("bn.running_var"), nullptr);
  EXPECT_NE(ck.find("optim.exp_avg.0"), nullptr);
}

TEST_F(CheckpointTest, RefusesMissingFile) {
  Rng rng(1);
  TinyNet net(5, rng);
  EXPECT_NE(load_error(net).find("cannot open"), std::string::npos);
}

TEST_F(CheckpointTest, RefusesFlippedByte) {
  Rng rng(1);
  TinyNet net(5, rng);
  Adam opt(net.parameters());
  save_trained(net, opt);
  std::string bytes = read_bytes();
  bytes[bytes.size() / 2] ^= 0x10;
  write_bytes(bytes);
  EXPECT_NE(load_error(net).find("checksum mismatch"), std::string::npos);
}

TEST_F(CheckpointTest, RefusesTruncatedFile) {
  Rng rng(1);
  TinyNet net(5, rng);
  Adam opt(net.parameters());
  save_trained(net, opt);
  std::string bytes = read_bytes();
  for (size_t keep : {bytes.size() - 3, bytes.size() / 2, size_t{12}}) {
    write_bytes(bytes.substr(0, keep));
    EXPECT_NE(load_error(net).find("truncated"), std::string::npos) << keep;
  }
}

TEST_F(CheckpointTest, RefusesWrongMagicAndVersion) {
  Rng rng(1);
  TinyNet net(5, rng);
  Adam opt(net.parameters());
  save_trained(net, opt);
  std::string bytes = read_bytes();
  std::string bad = bytes;
  bad[0] = 'X';
  write_bytes(bad);
  EXPECT_NE(load_error(net).find("bad magic"), std::string::npos);
  bad = bytes;
  bad[8] = 7;
  write_bytes(bad);
  EXPECT_NE(load_error(net).find("unsupported format version 7"), std::string::npos);
}

TEST_F(CheckpointTest, RefusesShapeMismatchAndMissingTensor) {
  Rng rng(1);
  TinyNet net(5, rng);
  Adam opt(net.parameters());
  save_trained(net, opt);
  TinyNet wider(6, rng);
  const Tensor before = wider.fc.weight.value();
  EXPECT_EQ(load_error(wider),
            "checkpoint " + path_ + ": tensor 'fc.weight' has shape [5, 4], model expects [6, 4]");
  EXPECT_EQ(max_abs_diff(before, wider.fc.weight.value()), 0.0f);  // nothing half-loaded

  Checkpoint partial = load_checkpoint(path_);
  partial.tensors.erase(partial.tensors.begin());
  save_checkpoint(path_, partial);
  EXPECT_EQ(load_error(net), "checkpoint " + path_ + ": missing tensor 'fc.weight'");
}

}  // namespace
}  // namespace gwrl::nn
