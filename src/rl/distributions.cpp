// Categorical and diagonal-Gaussian log-probabilities, entropies, sampling and their
// gradients, matching torch.distributions (as SB3 uses them).
#include "rl/distributions.h"

#include <cmath>

namespace gwrl::rl {
namespace {
constexpr float kHalfLog2Pi = 0.91893853320467274178f;  // 0.5 * log(2 pi)
}

float categorical_log_softmax(const float* logits, int n, float* log_probs) {
  float mx = logits[0];
  for (int j = 1; j < n; ++j) mx = std::max(mx, logits[j]);
  float sum = 0.0f;
  for (int j = 0; j < n; ++j) sum += std::exp(logits[j] - mx);
  const float log_z = mx + std::log(sum);
  float entropy = 0.0f;
  for (int j = 0; j < n; ++j) {
    log_probs[j] = logits[j] - log_z;
    entropy -= std::exp(log_probs[j]) * log_probs[j];
  }
  return entropy;
}

int categorical_sample(const float* log_probs, int n, Rng& rng) {
  const float u = rng.uniform();
  float cdf = 0.0f;
  for (int j = 0; j < n - 1; ++j) {
    cdf += std::exp(log_probs[j]);
    if (u < cdf) return j;
  }
  return n - 1;
}

int categorical_argmax(const float* logits, int n) {
  int best = 0;
  for (int j = 1; j < n; ++j)
    if (logits[j] > logits[best]) best = j;
  return best;
}

void categorical_backward(const float* log_probs, int n, int action, float entropy, float c_logp,
                          float c_ent, float* d_logits) {
  // d log p_a / dz_j = [j == a] - p_j ;  d H / dz_j = -p_j (log p_j + H)
  for (int j = 0; j < n; ++j) {
    const float p = std::exp(log_probs[j]);
    d_logits[j] = c_logp * ((j == action ? 1.0f : 0.0f) - p) - c_ent * p * (log_probs[j] + entropy);
  }
}

float gaussian_log_prob(const float* mean, const float* log_std, const float* action, int d) {
  float lp = 0.0f;
  for (int k = 0; k < d; ++k) {
    const float z = (action[k] - mean[k]) * std::exp(-log_std[k]);
    lp += -0.5f * z * z - log_std[k] - kHalfLog2Pi;
  }
  return lp;
}

float gaussian_entropy(const float* log_std, int d) {
  float h = 0.0f;
  for (int k = 0; k < d; ++k) h += 0.5f + kHalfLog2Pi + log_std[k];
  return h;
}

void gaussian_sample(const float* mean, const float* log_std, int d, Rng& rng, float* action) {
  for (int k = 0; k < d; ++k) action[k] = mean[k] + std::exp(log_std[k]) * rng.normal();
}

void gaussian_backward(const float* mean, const float* log_std, const float* action, int d,
                       float c_logp, float c_ent, float* d_mean, float* d_log_std) {
  for (int k = 0; k < d; ++k) {
    const float inv_std = std::exp(-log_std[k]);
    const float z = (action[k] - mean[k]) * inv_std;
    d_mean[k] += c_logp * z * inv_std;
    d_log_std[k] += c_logp * (z * z - 1.0f) + c_ent;
  }
}

}  // namespace gwrl::rl
