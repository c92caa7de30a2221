// torch.optim.Adam (no weight decay, no amsgrad) and torch.optim.RMSprop (not centred,
// no momentum) update rules.
#include "rl/flat_optimizer.h"

#include <cmath>

namespace gwrl::rl {

FlatOptimizer::FlatOptimizer(size_t num_params, Options options) : options_(options) {
  v_.assign(num_params, 0.0f);
  if (options.kind == Kind::adam) m_.assign(num_params, 0.0f);
}

void FlatOptimizer::step(float* params, const float* grads, double lr) {
  ++steps_;
  const size_t n = v_.size();
  if (options_.kind == Kind::adam) {
    const float b1 = static_cast<float>(options_.beta1), b2 = static_cast<float>(options_.beta2);
    const double bc1 = 1.0 - std::pow(options_.beta1, static_cast<double>(steps_));
    const double bc2 = 1.0 - std::pow(options_.beta2, static_cast<double>(steps_));
    const float step_size = static_cast<float>(lr / bc1);
    const float inv_sqrt_bc2 = static_cast<float>(1.0 / std::sqrt(bc2));
    const float eps = static_cast<float>(options_.eps);
    for (size_t i = 0; i < n; ++i) {
      const float g = grads[i];
      m_[i] = b1 * m_[i] + (1.0f - b1) * g;
      v_[i] = b2 * v_[i] + (1.0f - b2) * g * g;
      params[i] -= step_size * m_[i] / (std::sqrt(v_[i]) * inv_sqrt_bc2 + eps);
    }
  } else {
    const float a = static_cast<float>(options_.alpha), eps = static_cast<float>(options_.eps);
    const float lrf = static_cast<float>(lr);
    for (size_t i = 0; i < n; ++i) {
      const float g = grads[i];
      v_[i] = a * v_[i] + (1.0f - a) * g * g;
      params[i] -= lrf * g / (std::sqrt(v_[i]) + eps);
    }
  }
}

double clip_grad_norm(float* grads, size_t n, double max_norm) {
  double sq = 0.0;
  for (size_t i = 0; i < n; ++i) sq += static_cast<double>(grads[i]) * grads[i];
  const double norm = std::sqrt(sq);
  const double coef = max_norm / (norm + 1e-6);
  if (coef < 1.0) {
    const float c = static_cast<float>(coef);
    for (size_t i = 0; i < n; ++i) grads[i] *= c;
  }
  return norm;
}

}  // namespace gwrl::rl
