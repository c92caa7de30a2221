// The PPO clipped-surrogate loss and the A2C loss of SB3 2.2, with their per-sample
// derivatives with respect to log pi(a|s), the entropy and V(s). Sums are scaled by
// inv_total so a minibatch split into chunks adds up to the minibatch mean.
#pragma once

namespace gwrl::rl {

struct LossTerms {
  double policy_loss = 0;    // PPO: -mean(min(r A, clip(r) A)); A2C: -mean(A log pi)
  double value_loss = 0;     // mean((R - V)^2)
  double entropy_loss = 0;   // -mean(H)
  double approx_kl = 0;      // PPO: mean((r - 1) - log r)
  double clip_fraction = 0;  // PPO: mean(|r - 1| > clip)
  // policy_loss + ent_coef * entropy_loss + vf_coef * value_loss
  double total(double ent_coef, double vf_coef) const {
    return policy_loss + ent_coef * entropy_loss + vf_coef * value_loss;
  }
  LossTerms& operator+=(const LossTerms& o);
};

struct LossCoefficients {
  float clip_range = 0.2f, ent_coef = 0.0f, vf_coef = 0.5f;
};

// For n samples of a minibatch of `total` samples (inv_total = 1 / total). Writes the
// derivatives of the total loss: d_logp, d_entropy, d_value, each [n].
LossTerms ppo_loss(int n, float inv_total, const float* log_prob, const float* old_log_prob,
                   const float* advantages, const float* values, const float* returns,
                   const float* entropy, const LossCoefficients& c, float* d_logp, float* d_entropy,
                   float* d_value);
LossTerms a2c_loss(int n, float inv_total, const float* log_prob, const float* advantages,
                   const float* values, const float* returns, const float* entropy,
                   const LossCoefficients& c, float* d_logp, float* d_entropy, float* d_value);

// (A - mean) / (std + 1e-8) with torch's unbiased std, in place; n must be > 1.
void normalize_advantages(float* advantages, int n);

}  // namespace gwrl::rl
