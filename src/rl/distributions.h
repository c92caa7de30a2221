// The two action distributions of SB3's ActorCriticPolicy, row by row on raw arrays:
// Categorical over logits (discrete) and a diagonal Gaussian with a state-independent
// log-std (continuous), with the derivatives the PPO/A2C backward passes need.
#pragma once

#include "util/rng.h"

namespace gwrl::rl {

// --- Categorical(logits), one row of n logits ---
// log_probs[j] = log softmax(logits)[j]; returns the entropy -sum p log p.
float categorical_log_softmax(const float* logits, int n, float* log_probs);
// Draws an index by inverse CDF of softmax(logits) with one uniform draw.
int categorical_sample(const float* log_probs, int n, Rng& rng);
int categorical_argmax(const float* logits, int n);
// d/dlogits of (c_logp * log p[action] + c_ent * entropy), written to d_logits.
void categorical_backward(const float* log_probs, int n, int action, float entropy, float c_logp,
                          float c_ent, float* d_logits);

// --- Diagonal Gaussian(mean, exp(log_std)), dimension d ---
float gaussian_log_prob(const float* mean, const float* log_std, const float* action, int d);
float gaussian_entropy(const float* log_std, int d);
void gaussian_sample(const float* mean, const float* log_std, int d, Rng& rng, float* action);
// Adds d/dmean and d/dlog_std of (c_logp * log_prob + c_ent * entropy).
void gaussian_backward(const float* mean, const float* log_std, const float* action, int d,
                       float c_logp, float c_ent, float* d_mean, float* d_log_std);

}  // namespace gwrl::rl
