// `gwrl bench nn --only vae_factory_layers`: the Factory VAE's conv and conv-transpose layers
// one by one (shapes traced from models/vae.cpp at batch 32), forward and backward timed
// apart on each kernel path (the automatic choice, the patch-matrix GEMM, the direct
// kernels), with the bytes each pass must move at least and a roofline verdict: a layer
// whose FLOPs per byte are below the machine's (GEMM GFLOP/s over copy bandwidth) is
// memory-bound.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "cli/bench_nn.h"
#include "models/model_config.h"
#include "models/vae.h"
#include "nn/conv_kernels.h"
#include "nn/op_trace.h"
#include "nn/ops.h"
#include "util/rng.h"

namespace gwrl::cli {
namespace {

// Copy bandwidth in bytes/s (read + write) over buffers far larger than the caches.
double copy_bandwidth(const BenchSettings& settings) {
  const size_t n = size_t(1) << 24;  // 64 MiB per buffer
  std::vector<float> a(n, 1.0f), b(n, 0.0f);
  BenchSettings s = settings;
  s.min_seconds = std::min(settings.min_seconds, 0.5);
  s.min_steps = 3;
  const Timing t = time_repeated(s, [&] {
    std::memcpy(b.data(), a.data(), n * sizeof(float));
    a[n / 2] = b[n / 3] + 1.0f;
  });
  return 2.0 * double(n * sizeof(float)) / t.best_s;
}

struct LayerTiming {
  double forward_s = 0, backward_s = 0;
};

LayerTiming time_layer(const nn::OpRecord& op, bool input_grad, const BenchSettings& settings) {
  Rng rng(21);
  const nn::Tensor x = nn::Tensor::uniform(op.x, -1.0f, 1.0f, rng),
                   w = nn::Tensor::uniform(op.w, -0.1f, 0.1f, rng);
  const bool transpose = op.kind == "conv_transpose2d";
  auto forward = [&] {
    return transpose ? nn::conv_transpose2d_forward(x, w, nullptr, op.stride, op.padding,
                                                    op.output_padding)
                     : nn::conv2d_forward(x, w, nullptr, op.stride, op.padding);
  };
  const nn::Tensor gy = forward();
  nn::Tensor gx(x.shape()), gw(w.shape());
  BenchSettings s = settings;
  s.min_seconds = std::min(settings.min_seconds, 1.0);
  s.min_steps = 3;
  LayerTiming t;
  t.forward_s = time_repeated(s, [&] { forward(); }).best_s;
  t.backward_s = time_repeated(s, [&] {
                   nn::Conv2dGrads g{input_grad ? &gx : nullptr, &gw, nullptr};
                   if (transpose)
                     nn::conv_transpose2d_backward(x, w, gy, op.stride, op.padding, g);
                   else
                     nn::conv2d_backward(x, w, gy, op.stride, op.padding, g);
                 }).best_s;
  return t;
}

std::string shape_text(const nn::Shape& s) { return nn::shape_string(s); }

void bench_layers(int width, double roof_flops, double bandwidth, const BenchSettings& settings,
                  nlohmann::json& out) {
  models::VaeConfig config = models::vae_preset("factory", "cpu");
  config.width = width;
  const models::VaeModel vae(config, 3);
  Rng rng(13);
  const nn::Tensor images = nn::Tensor::uniform({32, 3, 128, 128}, 0.0f, 1.0f, rng);
  std::vector<nn::OpRecord> ops;
  {
    nn::OpTrace trace;
    models::vae_loss(vae, images, rng);
    ops = trace.ops();
  }
  nlohmann::json rows = nlohmann::json::array();
  const nn::ConvPath saved = nn::conv_path();
  for (size_t i = 0; i < ops.size(); ++i) {
    const nn::OpRecord& op = ops[i];
    if (op.kind != "conv2d" && op.kind != "conv_transpose2d") continue;
    const bool input_grad = i > 0;  // the first layer reads the images, which need no gradient
    const int64_t nx = nn::shape_numel(op.x), nw = nn::shape_numel(op.w);
    // Output elements: the forward's multiply-adds over taps per output (conv2d), or the
    // transposed convolution's output shape.
    int64_t out_elems = op.macs / (nw / op.w[0]);
    if (op.kind == "conv_transpose2d") {
      const int64_t ho = nn::conv_transpose_output_size(op.x[2], op.w[2], op.stride, op.padding,
                                                        op.output_padding);
      const int64_t wo = nn::conv_transpose_output_size(op.x[3], op.w[3], op.stride, op.padding,
                                                        op.output_padding);
      out_elems = op.x[0] * op.w[1] * ho * wo;
    }
    // At least: forward reads x, w and writes y; backward reads gy, x, w, reads and writes
    // gx (accumulated) and writes gw.
    const double bytes = 4.0 * double(nx + nw + out_elems) +
                         4.0 * double(out_elems + nx + 2 * nw + (input_grad ? 2 * nx : 0));
    const double flops = 2.0 * double(op.macs) * (input_grad ? 3.0 : 2.0);
    nlohmann::json row;
    row["layer"] = i;
    row["kind"] = op.kind;
    row["x"] = shape_text(op.x);
    row["w"] = shape_text(op.w);
    row["stride"] = op.stride;
    row["gflop"] = flops / 1e9;
    row["mbytes"] = bytes / 1e6;
    row["flop_per_byte"] = flops / bytes;
    row["bound"] = flops / bytes < roof_flops / bandwidth ? "memory" : "compute";
    for (const auto& [name, path] :
         {std::pair{"auto", nn::ConvPath::kAuto}, std::pair{"gemm", nn::ConvPath::kGemm},
          std::pair{"direct", nn::ConvPath::kDirect}}) {
      nn::set_conv_path(path);
      const LayerTiming t = time_layer(op, input_grad, settings);
      row[std::string(name) + "_forward_ms"] = t.forward_s * 1e3;
      row[std::string(name) + "_backward_ms"] = t.backward_s * 1e3;
      row[std::string(name) + "_gflops"] = flops / (t.forward_s + t.backward_s) / 1e9;
    }
    rows.push_back(row);
  }
  nn::set_conv_path(saved);
  out["vae_factory_w" + std::to_string(width) + "_layers"] = rows;
}

const BenchCaseRegistrar layers_case(
    {"vae_factory_layers",
     "Factory VAE conv layers one by one (width 16 and 128, batch 32), each kernel path", 22,
     [](const BenchSettings& s, nlohmann::json& o) {
       if (!o.contains("gemm_gflops"))
         throw std::runtime_error(
             "vae_factory_layers needs the gemm case: --only gemm,vae_factory_layers");
       const double roof = o.at("gemm_gflops").get<double>() * 1e9, bandwidth = copy_bandwidth(s);
       o["copy_bandwidth_gb_per_s"] = bandwidth / 1e9;
       for (const int width : {16, 128}) bench_layers(width, roof, bandwidth, s, o);
     }});

}  // namespace
}  // namespace gwrl::cli
