// Adam and RMSprop with PyTorch's update rules, on the policy's single flat parameter
// vector (one fused loop instead of one call per tensor), plus torch's clip_grad_norm_.
// SB3 uses Adam(eps=1e-5) for PPO and RMSprop(alpha=0.99, eps=1e-5) for A2C.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace gwrl::rl {

class FlatOptimizer {
 public:
  enum class Kind { adam, rmsprop };
  struct Options {
    Kind kind = Kind::adam;
    double beta1 = 0.9, beta2 = 0.999, eps = 1e-5;  // Adam
    double alpha = 0.99;                            // RMSprop (eps is shared)
  };
  FlatOptimizer(size_t num_params, Options options);

  // params -= update(grads) with learning rate lr.
  void step(float* params, const float* grads, double lr);

  Kind kind() const { return options_.kind; }
  int64_t step_count() const { return steps_; }
  // State for checkpoints: Adam's exp_avg / exp_avg_sq, RMSprop's square_avg (first).
  std::vector<float>& first_moment() { return m_; }
  std::vector<float>& second_moment() { return v_; }
  void set_step_count(int64_t steps) { steps_ = steps; }

 private:
  Options options_;
  std::vector<float> m_, v_;
  int64_t steps_ = 0;
};

// Scales grads so that their global L2 norm is at most max_norm (torch clip_grad_norm_:
// coefficient max_norm / (norm + 1e-6) when below 1). Returns the norm before clipping.
double clip_grad_norm(float* grads, size_t n, double max_norm);

}  // namespace gwrl::rl
