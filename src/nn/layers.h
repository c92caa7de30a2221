// Standard layers with PyTorch layouts, defaults and parameter names (weight, bias,
// running_mean, running_var), plus a small MLP builder.
#pragma once

#include <vector>

#include "nn/module.h"
#include "nn/ops.h"
#include "util/rng.h"

namespace gwrl::nn {

class Linear : public Module {
 public:
  Linear() = default;
  Linear(int64_t in, int64_t out, bool bias, Rng& rng);
  // x [N, in] -> [N, out]
  Var forward(const Var& x) const { return linear(x, weight, bias); }
  void own_parameters(ParamList& params, BufferList& buffers) override;

  Var weight;  // [out, in]
  Var bias;    // [out] or empty
};

class Conv2d : public Module {
 public:
  Conv2d() = default;
  Conv2d(int64_t in, int64_t out, int kernel, int stride, int padding, bool bias, Rng& rng);
  // x [N, in, H, W] -> [N, out, Ho, Wo]
  Var forward(const Var& x) const { return conv2d(x, weight, bias, stride, padding); }
  void own_parameters(ParamList& params, BufferList& buffers) override;

  Var weight;  // [out, in, k, k]
  Var bias;    // [out] or empty
  int stride = 1, padding = 0;
};

class ConvTranspose2d : public Module {
 public:
  ConvTranspose2d() = default;
  ConvTranspose2d(int64_t in, int64_t out, int kernel, int stride, int padding, int output_padding,
                  bool bias, Rng& rng);
  // x [N, in, H, W] -> [N, out, (H-1)*stride - 2*padding + k + output_padding, ...]
  Var forward(const Var& x) const {
    return conv_transpose2d(x, weight, bias, stride, padding, output_padding);
  }
  void own_parameters(ParamList& params, BufferList& buffers) override;

  Var weight;  // [in, out, k, k]
  Var bias;    // [out] or empty
  int stride = 1, padding = 0, output_padding = 0;
};

// BatchNorm1d for [N, C] inputs, BatchNorm2d for [N, C, H, W] (by input rank).
class BatchNorm : public Module {
 public:
  BatchNorm() = default;
  explicit BatchNorm(int64_t features, float momentum = 0.1f, float eps = 1e-5f);
  Var forward(const Var& x);
  void own_parameters(ParamList& params, BufferList& buffers) override;

  Var weight;           // gamma [C], ones
  Var bias;             // beta [C], zeros
  Tensor running_mean;  // [C], zeros
  Tensor running_var;   // [C], ones
  float momentum = 0.1f, eps = 1e-5f;
};

enum class Activation { kNone, kRelu, kTanh };
Var activate(const Var& x, Activation act);

// Linear layers sizes[0] -> sizes[1] -> ... with `act` between them (and after the last one
// if activate_last). Parameter names: "0.weight", "0.bias", "1.weight", ...
class Mlp : public Module {
 public:
  Mlp() = default;
  Mlp(const std::vector<int64_t>& sizes, Activation act, bool activate_last, Rng& rng);
  Var forward(const Var& x) const;
  void children(ChildList& out) override;

  std::vector<Linear> layers;
  Activation act = Activation::kRelu;
  bool activate_last = false;
};

}  // namespace gwrl::nn
