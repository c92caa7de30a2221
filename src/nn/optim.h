// Optimisers with torch.optim semantics (Adam / AdamW: Kingma & Ba 2015, Loshchilov &
// Hutter 2019; RMSprop: eps outside the sqrt, square average starting at 0), global
// gradient-norm clipping as torch.nn.utils.clip_grad_norm_, and learning-rate schedules.
#pragma once

#include <string>
#include <vector>

#include "nn/autodiff.h"
#include "nn/module.h"

namespace gwrl::nn {

class Optimizer {
 public:
  explicit Optimizer(std::vector<Var> params) : params_(std::move(params)) {}
  virtual ~Optimizer() = default;
  // Updates every parameter that has a gradient.
  virtual void step() = 0;
  void zero_grad();
  virtual void set_lr(float lr) = 0;
  virtual float lr() const = 0;
  // Named state tensors ("step", "exp_avg.3", ...) for checkpoints; pointers stay valid
  // until the next step().
  virtual BufferList state() = 0;
  int64_t steps() const { return static_cast<int64_t>(step_[0]); }
  const std::vector<Var>& params() const { return params_; }

 protected:
  // Allocates per-parameter state lazily so state() shapes match the parameters.
  void ensure_state(std::vector<Tensor>& slots);
  std::vector<Var> params_;
  Tensor step_ = Tensor::zeros({1});  // float: exact up to 2^24 steps
};

struct AdamOptions {
  float lr = 1e-3f;
  float beta1 = 0.9f;
  float beta2 = 0.999f;
  float eps = 1e-8f;
  float weight_decay = 0.0f;
  bool decoupled = false;  // AdamW
};

class Adam : public Optimizer {
 public:
  Adam(std::vector<Var> params, AdamOptions options = {});
  void step() override;
  void set_lr(float lr) override { options_.lr = lr; }
  float lr() const override { return options_.lr; }
  BufferList state() override;
  const AdamOptions& options() const { return options_; }

 private:
  AdamOptions options_;
  std::vector<Tensor> exp_avg_, exp_avg_sq_;
};

struct RmspropOptions {
  float lr = 1e-2f;
  float alpha = 0.99f;
  float eps = 1e-8f;
  float weight_decay = 0.0f;
  float momentum = 0.0f;
  bool centered = false;
};

class RMSprop : public Optimizer {
 public:
  RMSprop(std::vector<Var> params, RmspropOptions options = {});
  void step() override;
  void set_lr(float lr) override { options_.lr = lr; }
  float lr() const override { return options_.lr; }
  BufferList state() override;
  const RmspropOptions& options() const { return options_; }

 private:
  RmspropOptions options_;
  std::vector<Tensor> square_avg_, grad_avg_, momentum_buffer_;
};

// Global L2 norm of all gradients; scales them by max_norm / (norm + 1e-6) when that is
// below 1. Returns the norm before clipping.
float clip_grad_norm(const std::vector<Var>& params, float max_norm);

// Learning rate as a function of the step index (0-based).
class LrSchedule {
 public:
  static LrSchedule constant(float lr);
  // Linear from `start` at step 0 to `end` at step `total_steps` (held after).
  static LrSchedule linear(float start, float end, int64_t total_steps);
  // torch.optim.lr_scheduler.CosineAnnealingLR (closed form, T_max = total_steps): from
  // `lr` at step 0 down to `min_lr` at total_steps, held after.
  static LrSchedule cosine(float lr, int64_t total_steps, float min_lr = 0.0f);
  // torch.optim.lr_scheduler.OneCycleLR defaults: cosine annealing, pct_start 0.3,
  // div_factor 25, final_div_factor 1e4, two phases.
  static LrSchedule one_cycle(float max_lr, int64_t total_steps, float pct_start = 0.3f,
                              float div_factor = 25.0f, float final_div_factor = 1e4f);
  float at(int64_t step) const;

 private:
  enum class Kind { kConstant, kLinear, kCosine, kOneCycle } kind_ = Kind::kConstant;
  float a_ = 0, b_ = 0,
        c_ = 0;  // constant: a; linear, cosine: start, end; one-cycle: initial, max, min
  int64_t total_ = 1;
  float pct_start_ = 0.3f;
};

}  // namespace gwrl::nn
