// The im2col/GEMM convolution kernels against the direct-loop references, forward and
// backward, on random shapes with stride, padding, output padding and no-bias variants.
#include <gtest/gtest.h>

#include <cstring>
#include <sstream>

#include "nn/conv_kernels.h"
#include "nn/ops.h"
#include "nn/threads.h"

namespace gwrl::nn {
namespace {

struct ConvShape {
  int64_t n, c, h, w, o, k;
  int stride, padding, output_padding;
  bool bias;
};

void expect_close(const Tensor& a, const Tensor& b, float tol, const std::string& what) {
  ASSERT_EQ(a.shape(), b.shape()) << what;
  float scale = 1.0f;
  for (int64_t i = 0; i < b.numel(); ++i) scale = std::max(scale, std::fabs(b[i]));
  EXPECT_LE(max_abs_diff(a, b), tol * scale) << what;
}

// Random valid geometries for conv2d (transpose = false) or conv_transpose2d.
std::vector<ConvShape> random_shapes(Rng& rng, int count, bool transpose) {
  std::vector<ConvShape> out;
  while (static_cast<int>(out.size()) < count) {
    ConvShape s;
    s.n = rng.randint(1, 3);
    s.c = rng.randint(1, 4);
    s.o = rng.randint(1, 5);
    s.k = rng.randint(1, 5);
    s.h = rng.randint(1, 9);
    s.w = rng.randint(1, 9);
    s.stride = static_cast<int>(rng.randint(1, 3));
    s.padding = static_cast<int>(rng.randint(0, 2));
    s.output_padding = static_cast<int>(rng.randint(0, s.stride - 1));
    s.bias = rng.randint(0, 1) == 1;
    const bool valid =
        transpose
            ? conv_transpose_output_size(s.h, s.k, s.stride, s.padding, s.output_padding) > 0 &&
                  conv_transpose_output_size(s.w, s.k, s.stride, s.padding, s.output_padding) > 0
            : conv_output_size(s.h, s.k, s.stride, s.padding) > 0 &&
                  conv_output_size(s.w, s.k, s.stride, s.padding) > 0;
    if (valid) out.push_back(s);
  }
  // The Simple Shapes VAE's own geometries (scaled-down channels).
  if (transpose) {
    out.push_back({4, 12, 1, 1, 8, 8, 1, 0, 0, false});
    out.push_back({4, 8, 8, 8, 4, 4, 2, 1, 0, false});
  } else {
    out.push_back({4, 3, 32, 32, 8, 4, 2, 1, 0, false});
    out.push_back({2, 4, 33, 33, 3, 4, 1, 1, 0, true});
  }
  return out;
}

std::string describe(const ConvShape& s) {
  std::ostringstream out;
  out << 'n' << s.n << " c" << s.c << ' ' << s.h << 'x' << s.w << " o" << s.o << " k" << s.k << " s"
      << s.stride << " p" << s.padding << " op" << s.output_padding
      << (s.bias ? " bias" : " nobias");
  return out.str();
}

const char* path_name(ConvPath p) {
  return p == ConvPath::kGemm ? "gemm" : p == ConvPath::kDirect ? "direct" : "auto";
}

// Runs body under every kernel configuration: GEMM everywhere / direct kernels wherever
// they apply / the automatic choice, and whole-batch / few-sample / one-sample column chunks.
template <class F>
void for_each_kernel_config(F body) {
  const ConvPath path = conv_path();
  const int64_t limit = conv_workspace_limit();
  for (ConvPath p : {ConvPath::kGemm, ConvPath::kDirect, ConvPath::kAuto})
    for (int64_t l : {limit, int64_t{200}, int64_t{1}}) {
      set_conv_path(p);
      set_conv_workspace_limit(l);
      SCOPED_TRACE(std::string("path ") + path_name(p) + " workspace " + std::to_string(l));
      body();
    }
  set_conv_path(path);
  set_conv_workspace_limit(limit);
}

TEST(Conv, Conv2dFastMatchesReference) {
  for_each_kernel_config([] {
    Rng rng(7);
    for (const ConvShape& s : random_shapes(rng, 40, false)) {
      SCOPED_TRACE(describe(s));
      Tensor x = Tensor::randn({s.n, s.c, s.h, s.w}, rng),
             w = Tensor::randn({s.o, s.c, s.k, s.k}, rng);
      Tensor b = Tensor::randn({s.o}, rng);
      const Tensor* bp = s.bias ? &b : nullptr;
      Tensor y = conv2d_forward(x, w, bp, s.stride, s.padding);
      expect_close(y, conv2d_reference(x, w, bp, s.stride, s.padding), 1e-5f, "forward");
      Tensor gy = Tensor::randn(y.shape(), rng);
      Tensor gx(x.shape()), gw(w.shape()), gb(b.shape()), rx(x.shape()), rw(w.shape()),
          rb(b.shape());
      conv2d_backward(x, w, gy, s.stride, s.padding, {&gx, &gw, s.bias ? &gb : nullptr});
      conv2d_backward_reference(x, w, gy, s.stride, s.padding, {&rx, &rw, s.bias ? &rb : nullptr});
      expect_close(gx, rx, 1e-5f, "grad x");
      expect_close(gw, rw, 1e-5f, "grad w");
      expect_close(gb, rb, 1e-5f, "grad b");
    }
  });
}

TEST(Conv, ConvTranspose2dFastMatchesReference) {
  for_each_kernel_config([] {
    Rng rng(8);
    for (const ConvShape& s : random_shapes(rng, 40, true)) {
      SCOPED_TRACE(describe(s));
      Tensor x = Tensor::randn({s.n, s.c, s.h, s.w}, rng),
             w = Tensor::randn({s.c, s.o, s.k, s.k}, rng);
      Tensor b = Tensor::randn({s.o}, rng);
      const Tensor* bp = s.bias ? &b : nullptr;
      Tensor y = conv_transpose2d_forward(x, w, bp, s.stride, s.padding, s.output_padding);
      expect_close(y, conv_transpose2d_reference(x, w, bp, s.stride, s.padding, s.output_padding),
                   1e-5f, "forward");
      Tensor gy = Tensor::randn(y.shape(), rng);
      Tensor gx(x.shape()), gw(w.shape()), gb(b.shape()), rx(x.shape()), rw(w.shape()),
          rb(b.shape());
      conv_transpose2d_backward(x, w, gy, s.stride, s.padding, {&gx, &gw, s.bias ? &gb : nullptr});
      conv_transpose2d_backward_reference(x, w, gy, s.stride, s.padding,
                                          {&rx, &rw, s.bias ? &rb : nullptr});
      expect_close(gx, rx, 1e-5f, "grad x");
      expect_close(gw, rw, 1e-5f, "grad w");
      expect_close(gb, rb, 1e-5f, "grad b");
    }
  });
}

// Geometries on grids wide enough for the direct kernels (vector tiles of 16 and 32, with
// tails), odd sizes, stride 1 and 2, kernels 1, 3, 4, 5, output padding, and channel counts
// that fill a block of 8 (or 4) outputs and leave a remainder.
const ConvShape kConvTable[] = {
    {2, 3, 37, 41, 2, 4, 2, 1, 0, false},  {2, 8, 35, 50, 3, 3, 1, 1, 0, true},
    {3, 2, 20, 67, 9, 5, 1, 2, 0, false},  {2, 5, 33, 33, 3, 4, 1, 1, 0, true},
    {1, 3, 40, 70, 6, 1, 1, 0, 0, true},   {2, 4, 31, 45, 5, 3, 2, 1, 0, false},
    {2, 3, 64, 64, 16, 4, 2, 1, 0, false}, {2, 1, 17, 100, 13, 5, 2, 2, 0, true},
    {2, 2, 19, 36, 4, 4, 2, 0, 0, false},
};
const ConvShape kConvTransposeTable[] = {
    {2, 8, 16, 16, 8, 4, 2, 1, 0, false}, {2, 3, 20, 33, 5, 4, 2, 1, 1, true},
    {2, 4, 17, 19, 3, 3, 1, 1, 0, true},  {2, 9, 18, 40, 2, 5, 2, 2, 1, false},
    {1, 2, 16, 35, 10, 3, 2, 0, 1, true}, {2, 6, 21, 18, 4, 1, 1, 0, 0, false},
    {2, 5, 16, 48, 9, 5, 1, 0, 0, true},  {2, 8, 32, 32, 3, 4, 2, 1, 0, false},
};

TEST(Conv, Conv2dGeometryTableMatchesReference) {
  for_each_kernel_config([] {
    Rng rng(17);
    for (const ConvShape& s : kConvTable) {
      SCOPED_TRACE(describe(s));
      Tensor x = Tensor::randn({s.n, s.c, s.h, s.w}, rng),
             w = Tensor::randn({s.o, s.c, s.k, s.k}, rng);
      Tensor b = Tensor::randn({s.o}, rng);
      const Tensor* bp = s.bias ? &b : nullptr;
      Tensor y = conv2d_forward(x, w, bp, s.stride, s.padding);
      expect_close(y, conv2d_reference(x, w, bp, s.stride, s.padding), 1e-5f, "forward");
      Tensor gy = Tensor::randn(y.shape(), rng);
      // Non-zero starting gradients: the kernels must add to them.
      Tensor gx = Tensor::randn(x.shape(), rng), gw = Tensor::randn(w.shape(), rng), gb(b.shape());
      Tensor rx = gx, rw = gw, rb(b.shape());
      conv2d_backward(x, w, gy, s.stride, s.padding, {&gx, &gw, s.bias ? &gb : nullptr});
      conv2d_backward_reference(x, w, gy, s.stride, s.padding, {&rx, &rw, s.bias ? &rb : nullptr});
      expect_close(gx, rx, 1e-5f, "grad x");
      expect_close(gw, rw, 1e-5f, "grad w");
      expect_close(gb, rb, 1e-5f, "grad b");
    }
  });
}

TEST(Conv, ConvTranspose2dGeometryTableMatchesReference) {
  for_each_kernel_config([] {
    Rng rng(18);
    for (const ConvShape& s : kConvTransposeTable) {
      SCOPED_TRACE(describe(s));
      Tensor x = Tensor::randn({s.n, s.c, s.h, s.w}, rng),
             w = Tensor::randn({s.c, s.o, s.k, s.k}, rng);
      Tensor b = Tensor::randn({s.o}, rng);
      const Tensor* bp = s.bias ? &b : nullptr;
      Tensor y = conv_transpose2d_forward(x, w, bp, s.stride, s.padding, s.output_padding);
      expect_close(y, conv_transpose2d_reference(x, w, bp, s.stride, s.padding, s.output_padding),
                   1e-5f, "forward");
      Tensor gy = Tensor::randn(y.shape(), rng);
      Tensor gx = Tensor::randn(x.shape(), rng), gw = Tensor::randn(w.shape(), rng), gb(b.shape());
      Tensor rx = gx, rw = gw, rb(b.shape());
      conv_transpose2d_backward(x, w, gy, s.stride, s.padding, {&gx, &gw, s.bias ? &gb : nullptr});
      conv_transpose2d_backward_reference(x, w, gy, s.stride, s.padding,
                                          {&rx, &rw, s.bias ? &rb : nullptr});
      expect_close(gx, rx, 1e-5f, "grad x");
      expect_close(gw, rw, 1e-5f, "grad w");
      expect_close(gb, rb, 1e-5f, "grad b");
    }
  });
}

bool same_bits(const Tensor& a, const Tensor& b) {
  return a.shape() == b.shape() &&
         std::memcmp(a.data(), b.data(), size_t(a.numel()) * sizeof(float)) == 0;
}

// Every kernel path gives the same bits with 1, 2 and 3 threads (fixed partitions and sums).
TEST(Conv, ResultsDoNotDependOnTheThreadCount) {
  const int threads = num_threads();
  const ConvPath path = conv_path();
  for (ConvPath p : {ConvPath::kGemm, ConvPath::kDirect}) {
    set_conv_path(p);
    SCOPED_TRACE(path_name(p));
    for (const bool transpose : {false, true}) {
      const ConvShape s = transpose ? kConvTransposeTable[1] : kConvTable[6];
      Rng rng(19);
      Tensor x = Tensor::randn({8, s.c, s.h, s.w}, rng);
      Tensor w = transpose ? Tensor::randn({s.c, s.o, s.k, s.k}, rng)
                           : Tensor::randn({s.o, s.c, s.k, s.k}, rng);
      std::vector<Tensor> first;
      for (int t : {1, 2, 3}) {
        set_num_threads(t);
        Tensor y = transpose ? conv_transpose2d_forward(x, w, nullptr, s.stride, s.padding,
                                                        s.output_padding)
                             : conv2d_forward(x, w, nullptr, s.stride, s.padding);
        Tensor gx(x.shape()), gw(w.shape());
        if (transpose)
          conv_transpose2d_backward(x, w, y, s.stride, s.padding, {&gx, &gw, nullptr});
        else
          conv2d_backward(x, w, y, s.stride, s.padding, {&gx, &gw, nullptr});
        std::vector<Tensor> got = {y, gx, gw};
        if (first.empty()) first = got;
        for (size_t i = 0; i < got.size(); ++i)
          EXPECT_TRUE(same_bits(got[i], first[i])) << "threads " << t << " output " << i;
      }
    }
  }
  set_conv_path(path);
  set_num_threads(threads);
}

TEST(Conv, TransposedIsAdjointOfConv) {
  // <conv(x), y> == <x, convT(y)> for the same weight.
  Rng rng(9);
  Tensor x = Tensor::randn({2, 3, 7, 7}, rng), w = Tensor::randn({4, 3, 3, 3}, rng);
  Tensor y = conv2d_forward(x, w, nullptr, 2, 1);
  Tensor r = Tensor::randn(y.shape(), rng);
  const int op = static_cast<int>(x.dim(2) - conv_transpose_output_size(y.dim(2), 3, 2, 1, 0));
  ASSERT_EQ(op, static_cast<int>(x.dim(3) - conv_transpose_output_size(y.dim(3), 3, 2, 1, 0)));
  Tensor xt = conv_transpose2d_forward(r, w, nullptr, 2, 1, op);
  ASSERT_EQ(xt.shape(), x.shape());
  double lhs = 0, rhs = 0;
  for (int64_t i = 0; i < y.numel(); ++i) lhs += static_cast<double>(y[i]) * r[i];
  for (int64_t i = 0; i < x.numel(); ++i) rhs += static_cast<double>(x[i]) * xt[i];
  EXPECT_NEAR(lhs, rhs, 1e-3 * std::fabs(lhs) + 1e-3);
}

TEST(Conv, ShapeErrorsNameTheOp) {
  Var x(Tensor({1, 3, 8, 8})), w(Tensor({4, 2, 3, 3}));
  try {
    conv2d(x, w, Var(), 1, 0);
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("conv2d"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("[1, 3, 8, 8]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(
      conv_transpose2d(Var(Tensor({1, 3, 4, 4})), Var(Tensor({3, 2, 3, 3})), Var(), 2, 0, 2),
      std::invalid_argument);
}

// A kernel wider than the padded input has no position; with stride > 1 integer division
// once reported one output and the kernel read past the input.
TEST(Conv, KernelWiderThanPaddedInputIsRefused) {
  EXPECT_EQ(conv_output_size(2, 5, 3, 1), 0);
  EXPECT_EQ(conv_output_size(3, 5, 2, 1), 1);
  EXPECT_THROW(conv2d(Var(Tensor({1, 1, 2, 2})), Var(Tensor({1, 1, 5, 5})), Var(), 3, 1),
               std::invalid_argument);
}

}  // namespace
}  // namespace gwrl::nn
