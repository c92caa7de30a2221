// Layer construction with torch.nn default initialisation.
#include "nn/layers.h"

#include <stdexcept>
#include <string>

#include "nn/init.h"

namespace gwrl::nn {
namespace {
void add_weight_and_bias(ParamList& params, Var& weight, Var& bias) {
  params.emplace_back("weight", &weight);
  if (bias.defined()) params.emplace_back("bias", &bias);
}
void require_positive(int64_t v, const char* what) {
  if (v <= 0)
    throw std::invalid_argument(std::string(what) + " must be positive, got " + std::to_string(v));
}
}  // namespace

Linear::Linear(int64_t in, int64_t out, bool with_bias, Rng& rng) {
  require_positive(in, "Linear: in_features");
  require_positive(out, "Linear: out_features");
  Tensor w(Shape{out, in});
  kaiming_uniform_default(w, rng);
  weight = Var(std::move(w), true);
  if (with_bias) {
    Tensor b(Shape{out});
    bias_uniform_default(b, in, rng);
    bias = Var(std::move(b), true);
  }
}

void Linear::own_parameters(ParamList& params, BufferList&) {
  add_weight_and_bias(params, weight, bias);
}

Conv2d::Conv2d(int64_t in, int64_t out, int kernel, int stride_, int padding_, bool with_bias,
               Rng& rng)
    : stride(stride_), padding(padding_) {
  require_positive(in, "Conv2d: in_channels");
  require_positive(out, "Conv2d: out_channels");
  require_positive(kernel, "Conv2d: kernel");
  Tensor w(Shape{out, in, kernel, kernel});
  kaiming_uniform_default(w, rng);
  const int64_t fan = fan_in(w);
  weight = Var(std::move(w), true);
  if (with_bias) {
    Tensor b(Shape{out});
    bias_uniform_default(b, fan, rng);
    bias = Var(std::move(b), true);
  }
}

void Conv2d::own_parameters(ParamList& params, BufferList&) {
  add_weight_and_bias(params, weight, bias);
}

ConvTranspose2d::ConvTranspose2d(int64_t in, int64_t out, int kernel, int stride_, int padding_,
                                 int output_padding_, bool with_bias, Rng& rng)
    : stride(stride_), padding(padding_), output_padding(output_padding_) {
  require_positive(in, "ConvTranspose2d: in_channels");
  require_positive(out, "ConvTranspose2d: out_channels");
  require_positive(kernel, "ConvTranspose2d: kernel");
  Tensor w(Shape{in, out, kernel, kernel});
  kaiming_uniform_default(w, rng);
  const int64_t fan = fan_in(w);  // out * k * k, as torch
  weight = Var(std::move(w), true);
  if (with_bias) {
    Tensor b(Shape{out});
    bias_uniform_default(b, fan, rng);
    bias = Var(std::move(b), true);
  }
}

void ConvTranspose2d::own_parameters(ParamList& params, BufferList&) {
  add_weight_and_bias(params, weight, bias);
}

BatchNorm::BatchNorm(int64_t features, float momentum_, float eps_)
    : weight(Tensor::ones({features}), true),
      bias(Tensor::zeros({features}), true),
      running_mean(Tensor::zeros({features})),
      running_var(Tensor::ones({features})),
      momentum(momentum_),
      eps(eps_) {
  require_positive(features, "BatchNorm: features");
}

Var BatchNorm::forward(const Var& x) {
  return batch_norm(x, weight, bias, running_mean, running_var, training(), momentum, eps);
}

void BatchNorm::own_parameters(ParamList& params, BufferList& buffers) {
  params.emplace_back("weight", &weight);
  params.emplace_back("bias", &bias);
  buffers.emplace_back("running_mean", &running_mean);
  buffers.emplace_back("running_var", &running_var);
}

Var activate(const Var& x, Activation act) {
  switch (act) {
    case Activation::kRelu:
      return relu(x);
    case Activation::kTanh:
      return tanh(x);
    case Activation::kNone:
      break;
  }
  return x;
}

Mlp::Mlp(const std::vector<int64_t>& sizes, Activation act_, bool activate_last_, Rng& rng)
    : act(act_), activate_last(activate_last_) {
  if (sizes.size() < 2)
    throw std::invalid_argument("Mlp: needs at least an input and an output size");
  for (size_t i = 0; i + 1 < sizes.size(); ++i)
    layers.emplace_back(sizes[i], sizes[i + 1], true, rng);
}

Var Mlp::forward(const Var& x) const {
  Var h = x;
  for (size_t i = 0; i < layers.size(); ++i) {
    h = layers[i].forward(h);
    if (i + 1 < layers.size() || activate_last) h = activate(h, act);
  }
  return h;
}

void Mlp::children(ChildList& out) {
  for (size_t i = 0; i < layers.size(); ++i) out.emplace_back(std::to_string(i), &layers[i]);
}

}  // namespace gwrl::nn
