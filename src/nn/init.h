// Parameter initialisers with PyTorch's defaults (torch.nn.init): kaiming_uniform with
// a = sqrt(5) for weights, uniform(+-1/sqrt(fan_in)) for biases, and orthogonal_ (Saxe et
// al. 2014) as used by Stable-Baselines3 policies.
#pragma once

#include "nn/tensor.h"
#include "util/rng.h"

namespace gwrl::nn {

// fan_in as torch computes it: weight.size(1) * receptive field (for ConvTranspose weights
// [C_in, C_out, kh, kw] that is C_out * kh * kw).
int64_t fan_in(const Tensor& weight);
// kaiming_uniform_(a = sqrt(5)): uniform(+-1/sqrt(fan_in)).
void kaiming_uniform_default(Tensor& weight, Rng& rng);
// uniform(+-1/sqrt(fan_in)) for a bias of a layer with that fan_in.
void bias_uniform_default(Tensor& bias, int64_t fan_in, Rng& rng);
// Orthogonal rows/cols (QR of a normal matrix with sign correction) times gain; tensors of
// rank >= 2 are treated as [dim0, rest].
void orthogonal(Tensor& weight, float gain, Rng& rng);

}  // namespace gwrl::nn
