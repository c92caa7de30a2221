// Rollout storage and GAE, as SB3 2.2 RolloutBuffer.compute_returns_and_advantage.
#include "rl/rollout_buffer.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace gwrl::rl {

RolloutBuffer::RolloutBuffer(int n_steps, int n_envs, int obs_dim, int action_dim)
    : n_steps_(n_steps), n_envs_(n_envs), obs_dim_(obs_dim), action_dim_(action_dim) {
  if (n_steps < 1 || n_envs < 1 || obs_dim < 1 || action_dim < 1)
    throw std::invalid_argument("rollout buffer: every dimension must be >= 1");
  const size_t n = static_cast<size_t>(n_steps) * n_envs;
  obs_.assign(n * obs_dim, 0.0f);
  actions_.assign(n * action_dim, 0.0f);
  rewards_.assign(n, 0.0f);
  values_.assign(n, 0.0f);
  log_probs_.assign(n, 0.0f);
  advantages_.assign(n, 0.0f);
  returns_.assign(n, 0.0f);
  episode_starts_.assign(n, 0);
}

void RolloutBuffer::commit() {
  if (full()) throw std::logic_error("rollout buffer: commit on a full buffer");
  ++pos_;
}

void RolloutBuffer::compute_returns_and_advantage(const float* last_values, const uint8_t* dones,
                                                  float gamma, float gae_lambda) {
  if (!full()) throw std::logic_error("rollout buffer: GAE needs a full buffer");
  compute_gae(n_steps_, n_envs_, rewards_.data(), values_.data(), episode_starts_.data(),
              last_values, dones, gamma, gae_lambda, advantages_.data(), returns_.data());
}

void compute_gae(int n_steps, int n_envs, const float* rewards, const float* values,
                 const uint8_t* episode_starts, const float* last_values, const uint8_t* dones,
                 float gamma, float gae_lambda, float* advantages, float* returns) {
  for (int e = 0; e < n_envs; ++e) {
    float last_gae = 0.0f;
    for (int t = n_steps - 1; t >= 0; --t) {
      const size_t i = static_cast<size_t>(t) * n_envs + e;
      float next_non_terminal, next_value;
      if (t == n_steps - 1) {
        next_non_terminal = 1.0f - static_cast<float>(dones[e]);
        next_value = last_values[e];
      } else {
        const size_t j = i + n_envs;
        next_non_terminal = 1.0f - static_cast<float>(episode_starts[j]);
        next_value = values[j];
      }
      const float delta = rewards[i] + gamma * next_value * next_non_terminal - values[i];
      last_gae = delta + gamma * gae_lambda * next_non_terminal * last_gae;
      advantages[i] = last_gae;
      returns[i] = last_gae + values[i];
    }
  }
}

double explained_variance(const float* y_pred, const float* y_true, int n) {
  double mt = 0, md = 0;
  for (int i = 0; i < n; ++i) {
    mt += y_true[i];
    md += static_cast<double>(y_true[i]) - y_pred[i];
  }
  mt /= n;
  md /= n;
  double vt = 0, vd = 0;
  for (int i = 0; i < n; ++i) {
    const double t = y_true[i] - mt, d = static_cast<double>(y_true[i]) - y_pred[i] - md;
    vt += t * t;
    vd += d * d;
  }
  if (vt == 0) return std::numeric_limits<double>::quiet_NaN();
  return 1.0 - vd / vt;
}

}  // namespace gwrl::rl
