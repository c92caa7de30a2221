// Optimiser updates written to match torch.optim's single-tensor code paths.
#include "nn/optim.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace gwrl::nn {

void Optimizer::zero_grad() {
  for (Var& p : params_) p.zero_grad();
}

void Optimizer::ensure_state(std::vector<Tensor>& slots) {
  if (slots.size() == params_.size()) return;
  slots.clear();
  for (const Var& p : params_) slots.emplace_back(p.shape(), 0.0f);
}

Adam::Adam(std::vector<Var> params, AdamOptions options)
    : Optimizer(std::move(params)), options_(options) {
  for (const Var& p : params_)
    if (!p.defined()) throw std::invalid_argument("Adam: undefined parameter");
  ensure_state(exp_avg_);
  ensure_state(exp_avg_sq_);
}

void Adam::step() {
  step_[0] += 1.0f;
  const double t = step_[0];
  const float bc1 = static_cast<float>(1.0 - std::pow(static_cast<double>(options_.beta1), t));
  const float bc2 = static_cast<float>(1.0 - std::pow(static_cast<double>(options_.beta2), t));
  const float step_size = options_.lr / bc1, bc2_sqrt = std::sqrt(bc2);
  const float b1 = options_.beta1, b2 = options_.beta2, eps = options_.eps,
              wd = options_.weight_decay;
  for (size_t i = 0; i < params_.size(); ++i) {
    Var& p = params_[i];
    if (!p.has_grad()) continue;
    float* w = p.mutable_value().data();
    const float* g = p.grad().data();
    float* m = exp_avg_[i].data();
    float* v = exp_avg_sq_[i].data();
    const int64_t n = p.numel();
    if (options_.decoupled && wd != 0.0f) {
      const float keep = 1.0f - options_.lr * wd;
      for (int64_t k = 0; k < n; ++k) w[k] *= keep;
    }
    const bool l2 = !options_.decoupled && wd != 0.0f;
    for (int64_t k = 0; k < n; ++k) {
      const float gk = l2 ? g[k] + wd * w[k] : g[k];
      m[k] = b1 * m[k] + (1.0f - b1) * gk;
      v[k] = b2 * v[k] + (1.0f - b2) * gk * gk;
      w[k] -= step_size * m[k] / (std::sqrt(v[k]) / bc2_sqrt + eps);
    }
  }
}

BufferList Adam::state() {
  BufferList out{{"step", &step_}};
  for (size_t i = 0; i < params_.size(); ++i) {
    out.emplace_back("exp_avg." + std::to_string(i), &exp_avg_[i]);
    out.emplace_back("exp_avg_sq." + std::to_string(i), &exp_avg_sq_[i]);
  }
  return out;
}

RMSprop::RMSprop(std::vector<Var> params, RmspropOptions options)
    : Optimizer(std::move(params)), options_(options) {
  for (const Var& p : params_)
    if (!p.defined()) throw std::invalid_argument("RMSprop: undefined parameter");
  ensure_state(square_avg_);
  if (options_.centered) ensure_state(grad_avg_);
  if (options_.momentum > 0.0f) ensure_state(momentum_buffer_);
}

void RMSprop::step() {
  step_[0] += 1.0f;
  const float a = options_.alpha, eps = options_.eps, wd = options_.weight_decay, lr = options_.lr;
  for (size_t i = 0; i < params_.size(); ++i) {
    Var& p = params_[i];
    if (!p.has_grad()) continue;
    float* w = p.mutable_value().data();
    const float* g = p.grad().data();
    float* sq = square_avg_[i].data();
    float* ga = options_.centered ? grad_avg_[i].data() : nullptr;
    float* buf = options_.momentum > 0.0f ? momentum_buffer_[i].data() : nullptr;
    const int64_t n = p.numel();
    for (int64_t k = 0; k < n; ++k) {
      const float gk = wd != 0.0f ? g[k] + wd * w[k] : g[k];
      sq[k] = a * sq[k] + (1.0f - a) * gk * gk;
      float avg;
      if (ga) {
        ga[k] = a * ga[k] + (1.0f - a) * gk;
        avg = std::sqrt(sq[k] - ga[k] * ga[k]) + eps;
      } else {
        avg = std::sqrt(sq[k]) + eps;
      }
      if (buf) {
        buf[k] = options_.momentum * buf[k] + gk / avg;
        w[k] -= lr * buf[k];
      } else {
        w[k] -= lr * gk / avg;
      }
    }
  }
}

BufferList RMSprop::state() {
  BufferList out{{"step", &step_}};
  for (size_t i = 0; i < params_.size(); ++i) {
    out.emplace_back("square_avg." + std::to_string(i), &square_avg_[i]);
    if (options_.centered) out.emplace_back("grad_avg." + std::to_string(i), &grad_avg_[i]);
    if (options_.momentum > 0.0f)
      out.emplace_back("momentum_buffer." + std::to_string(i), &momentum_buffer_[i]);
  }
  return out;
}

float clip_grad_norm(const std::vector<Var>& params, float max_norm) {
  double total = 0.0;
  for (const Var& p : params) {
    if (!p.has_grad()) continue;
    total += p.grad().array().cast<double>().square().sum();
  }
  const float norm = static_cast<float>(std::sqrt(total));
  const float coef = max_norm / (norm + 1e-6f);
  if (coef < 1.0f) {
    for (Var p : params)  // Var is a handle: the copy shares the gradient
      if (p.has_grad()) p.mutable_grad().scale_(coef);
  }
  return norm;
}

LrSchedule LrSchedule::constant(float lr) {
  LrSchedule s;
  s.kind_ = Kind::kConstant;
  s.a_ = lr;
  return s;
}

LrSchedule LrSchedule::linear(float start, float end, int64_t total_steps) {
  if (total_steps <= 0)
    throw std::invalid_argument("LrSchedule::linear: total_steps must be positive");
  LrSchedule s;
  s.kind_ = Kind::kLinear;
  s.a_ = start;
  s.b_ = end;
  s.total_ = total_steps;
  return s;
}

LrSchedule LrSchedule::cosine(float lr, int64_t total_steps, float min_lr) {
  if (total_steps <= 0)
    throw std::invalid_argument("LrSchedule::cosine: total_steps must be positive");
  LrSchedule s = linear(lr, min_lr, total_steps);
  s.kind_ = Kind::kCosine;
  return s;
}

LrSchedule LrSchedule::one_cycle(float max_lr, int64_t total_steps, float pct_start,
                                 float div_factor, float final_div_factor) {
  if (total_steps <= 1)
    throw std::invalid_argument("LrSchedule::one_cycle: total_steps must be > 1");
  LrSchedule s;
  s.kind_ = Kind::kOneCycle;
  s.a_ = max_lr / div_factor;
  s.b_ = max_lr;
  s.c_ = s.a_ / final_div_factor;
  s.total_ = total_steps;
  s.pct_start_ = pct_start;
  return s;
}

namespace {
float cos_anneal(float start, float end, double pct) {
  return static_cast<float>(end + (start - end) / 2.0 * (std::cos(std::numbers::pi * pct) + 1.0));
}
}  // namespace

float LrSchedule::at(int64_t step) const {
  switch (kind_) {
    case Kind::kConstant:
      return a_;
    case Kind::kLinear: {
      const double f =
          std::min<double>(1.0, static_cast<double>(step) / static_cast<double>(total_));
      return static_cast<float>(a_ + (b_ - a_) * f);
    }
    case Kind::kCosine:
      return cos_anneal(
          a_, b_, std::min<double>(1.0, static_cast<double>(step) / static_cast<double>(total_)));
    case Kind::kOneCycle: {
      // Same phase boundaries as torch: warm-up ends at pct_start*total - 1, annealing at total
      // - 1.
      const double up_end = static_cast<double>(pct_start_) * static_cast<double>(total_) - 1.0;
      const double down_end = static_cast<double>(total_) - 1.0;
      const double t = static_cast<double>(step);
      if (t <= up_end) return cos_anneal(a_, b_, t / up_end);
      return cos_anneal(b_, c_, (t - up_end) / (down_end - up_end));
    }
  }
  return a_;
}

}  // namespace gwrl::nn
