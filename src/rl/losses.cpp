// PPO (SB3 ppo.py train()) and A2C (SB3 a2c.py train()) losses and their gradients.
// torch.min splits the gradient at ties and clamp passes it inside [1-c, 1+c], so the
// unclipped term carries the gradient exactly when r A <= clip(r) A.
#include "rl/losses.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace gwrl::rl {

LossTerms& LossTerms::operator+=(const LossTerms& o) {
  policy_loss += o.policy_loss;
  value_loss += o.value_loss;
  entropy_loss += o.entropy_loss;
  approx_kl += o.approx_kl;
  clip_fraction += o.clip_fraction;
  return *this;
}

namespace {

// Value and entropy parts, shared by PPO and A2C.
void value_and_entropy(int n, float inv_total, const float* values, const float* returns,
                       const float* entropy, const LossCoefficients& c, LossTerms& t,
                       float* d_entropy, float* d_value) {
  double vl = 0, el = 0;
  for (int i = 0; i < n; ++i) {
    const float diff = values[i] - returns[i];
    vl += static_cast<double>(diff) * diff;
    el -= entropy[i];
    d_value[i] = c.vf_coef * 2.0f * diff * inv_total;
    d_entropy[i] = -c.ent_coef * inv_total;
  }
  t.value_loss = vl * inv_total;
  t.entropy_loss = el * inv_total;
}

}  // namespace

LossTerms ppo_loss(int n, float inv_total, const float* log_prob, const float* old_log_prob,
                   const float* advantages, const float* values, const float* returns,
                   const float* entropy, const LossCoefficients& c, float* d_logp, float* d_entropy,
                   float* d_value) {
  LossTerms t;
  double pl = 0, kl = 0, clipped = 0;
  const float lo = 1.0f - c.clip_range, hi = 1.0f + c.clip_range;
  for (int i = 0; i < n; ++i) {
    const float log_ratio = log_prob[i] - old_log_prob[i];
    const float r = std::exp(log_ratio);
    const float a = advantages[i];
    const float unclipped = r * a, clipped_term = std::clamp(r, lo, hi) * a;
    pl -= std::min(unclipped, clipped_term);
    // d(-min)/d log pi = -A r where the unclipped term is the minimum, else 0.
    d_logp[i] = unclipped <= clipped_term ? -a * r * inv_total : 0.0f;
    kl += (r - 1.0f) - log_ratio;
    if (std::abs(r - 1.0f) > c.clip_range) clipped += 1;
  }
  t.policy_loss = pl * inv_total;
  t.approx_kl = kl * inv_total;
  t.clip_fraction = clipped * inv_total;
  value_and_entropy(n, inv_total, values, returns, entropy, c, t, d_entropy, d_value);
  return t;
}

LossTerms a2c_loss(int n, float inv_total, const float* log_prob, const float* advantages,
                   const float* values, const float* returns, const float* entropy,
                   const LossCoefficients& c, float* d_logp, float* d_entropy, float* d_value) {
  LossTerms t;
  double pl = 0;
  for (int i = 0; i < n; ++i) {
    pl -= static_cast<double>(advantages[i]) * log_prob[i];
    d_logp[i] = -advantages[i] * inv_total;
  }
  t.policy_loss = pl * inv_total;
  value_and_entropy(n, inv_total, values, returns, entropy, c, t, d_entropy, d_value);
  return t;
}

void normalize_advantages(float* advantages, int n) {
  if (n < 2) throw std::invalid_argument("normalize_advantages: needs at least 2 samples");
  double mean = 0;
  for (int i = 0; i < n; ++i) mean += advantages[i];
  mean /= n;
  double var = 0;
  for (int i = 0; i < n; ++i) var += (advantages[i] - mean) * (advantages[i] - mean);
  const double std = std::sqrt(var / (n - 1));
  for (int i = 0; i < n; ++i)
    advantages[i] = static_cast<float>((advantages[i] - mean) / (std + 1e-8));
}

}  // namespace gwrl::rl
