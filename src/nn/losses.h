// Losses and distribution helpers used by the VAEs, the Global Workspace (CLIP contrastive
// loss, Radford et al. 2021) and the policies (SB3 Categorical / DiagGaussian semantics).
#pragma once

#include <vector>

#include "nn/autodiff.h"

namespace gwrl::nn {

// Mean over all elements of (pred - target)^2 (shapes must match) -> {}
Var mse_loss(const Var& pred, const Var& target);
// Sum over all elements of (pred - target)^2 -> {}
Var sse_loss(const Var& pred, const Var& target);
// KL(N(mu, exp(logvar)) || N(0, I)) summed over features: mu, logvar [N, D] -> [N]
Var gaussian_kl_standard(const Var& mu, const Var& logvar);
// KL(N(mu1, exp(lv1)) || N(mu2, exp(lv2))) diagonal, summed over features -> [N]
Var gaussian_kl(const Var& mu1, const Var& logvar1, const Var& mu2, const Var& logvar2);
// -mean_i log_probs[i, targets[i]]: log_probs [N, K] -> {}
Var nll_loss(const Var& log_probs, const std::vector<int>& targets);
// nll_loss(log_softmax(logits, 1), targets)
Var cross_entropy(const Var& logits, const std::vector<int>& targets);
// Symmetric CLIP loss: za, zb [N, D] rows L2-normalised, logits = scale * za zb^T, targets
// the diagonal; mean of the two cross-entropies (rows and columns) -> {}
Var clip_loss(const Var& za, const Var& zb, float logit_scale);
// log softmax(logits)[i, actions[i]]: logits [N, K] -> [N]
Var categorical_log_prob(const Var& logits, const std::vector<int>& actions);
// -sum_k p log p: logits [N, K] -> [N]
Var categorical_entropy(const Var& logits);
// Diagonal Gaussian log density summed over D: mean [N, D], log_std [D], actions [N, D] -> [N]
Var gaussian_log_prob(const Var& mean, const Var& log_std, const Tensor& actions);
// Entropy of the diagonal Gaussian, repeated for N rows: log_std [D] -> [N]
Var gaussian_entropy(const Var& log_std, int64_t n);

}  // namespace gwrl::nn
