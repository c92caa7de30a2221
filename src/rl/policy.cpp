// Actor-critic MLP with hand-written forward/backward (Eigen GEMMs on a flat parameter
// vector). Layout and initialisation follow SB3 2.2 ActorCriticPolicy (ortho_init=True).
// GCC 12 reports false -Wmaybe-uninitialized warnings inside Eigen's AVX-512 GEMM packing
// (ptranspose); they are not about this code.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include "rl/policy.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "nn/init.h"
#include "nn/tensor.h"
#include "rl/distributions.h"

namespace gwrl::rl {
namespace {

using ConstMap = Eigen::Map<const RowMatrix>;
using MutMap = Eigen::Map<RowMatrix>;
using ConstRowVec = Eigen::Map<const Eigen::RowVectorXf>;
using MutRowVec = Eigen::Map<Eigen::RowVectorXf>;

// Eigen would split these small GEMMs over OpenMP threads (its heuristic fires from
// 128x64x64 on), which costs more than it gains and oversubscribes the trainer's own
// chunk threads. The guard keeps them on the calling thread: OpenMP's thread count is a
// per-thread setting; Eigen's own (nn::set_num_threads sets it) is process-wide, so while
// it is lowered other threads' Eigen products also run serially (slower, never wrong).
struct SerialEigen {
  int omp_previous = omp_get_max_threads();
  int eigen_previous = 0;
  SerialEigen() {
    if (omp_previous != 1) omp_set_num_threads(1);
    if (Eigen::nbThreads() != 1) {
      eigen_previous = Eigen::nbThreads();
      Eigen::setNbThreads(1);
    }
  }
  ~SerialEigen() {
    if (eigen_previous) Eigen::setNbThreads(eigen_previous);
    if (omp_previous != 1) omp_set_num_threads(omp_previous);
  }
};

void ensure_size(RowMatrix& m, int rows, int cols) {
  if (m.rows() != rows || m.cols() != cols) m.resize(rows, cols);
}

}  // namespace

void orthogonal_init(float* w, int rows, int cols, float gain, Rng& rng) {
  nn::Tensor t({rows, cols});
  nn::orthogonal(t, gain, rng);
  std::copy(t.data(), t.data() + t.numel(), w);
}

ActorCriticPolicy::ActorCriticPolicy(int obs_dim, const envs::ActionSpace& space,
                                     const PolicyConfig& config, Rng& init_rng)
    : obs_dim_(obs_dim), space_(space), config_(config) {
  if (obs_dim < 1) throw std::invalid_argument("policy: observation dimension must be >= 1");
  if (space.n < 1) throw std::invalid_argument("policy: the action space is empty");
  if (!space.discrete && !(space.low < space.high))
    throw std::invalid_argument("policy: continuous action box needs low < high");
  add_mlp("mlp_extractor.policy_net", config.pi_hidden, pi_layers_);
  add_mlp("mlp_extractor.value_net", config.vf_hidden, vf_layers_);
  action_head_ = add_linear("action_net", pi_layers_.back().out, head_dim());
  value_head_ = add_linear("value_net", vf_layers_.back().out, 1);
  if (!space.discrete) {
    log_std_offset_ = params_.size();
    info_.push_back({"log_std", {space.n}, log_std_offset_, static_cast<size_t>(space.n)});
    params_.resize(params_.size() + space.n, config.log_std_init);
  }
  init_params(init_rng);
}

ActorCriticPolicy::Layer ActorCriticPolicy::add_linear(const std::string& name, int in, int out) {
  Layer l{in, out, params_.size(), 0};
  const size_t wsize = static_cast<size_t>(in) * out;
  info_.push_back({name + ".weight", {out, in}, l.w, wsize});
  l.b = l.w + wsize;
  info_.push_back({name + ".bias", {out}, l.b, static_cast<size_t>(out)});
  params_.resize(l.b + out, 0.0f);
  return l;
}

void ActorCriticPolicy::add_mlp(const std::string& prefix, const std::vector<int>& hidden,
                                std::vector<Layer>& layers) {
  int in = obs_dim_;
  for (size_t i = 0; i < hidden.size(); ++i) {
    // Index 2*i as in nn.Sequential(Linear, Tanh, Linear, Tanh).
    layers.push_back(add_linear(prefix + "." + std::to_string(2 * i), in, hidden[i]));
    in = hidden[i];
  }
}

void ActorCriticPolicy::init_params(Rng& rng) {
  auto init = [&](const Layer& l, float gain) {
    float* w = params_.data() + l.w;
    float* b = params_.data() + l.b;
    if (config_.ortho_init) {
      orthogonal_init(w, l.out, l.in, gain, rng);
      std::fill(b, b + l.out, 0.0f);
    } else {
      // PyTorch's nn.Linear default: U(-1/sqrt(in), 1/sqrt(in)) for weights and biases.
      const float bound = 1.0f / std::sqrt(static_cast<float>(l.in));
      for (int i = 0; i < l.out * l.in; ++i) w[i] = rng.uniform(-bound, bound);
      for (int i = 0; i < l.out; ++i) b[i] = rng.uniform(-bound, bound);
    }
  };
  const float sqrt2 = std::sqrt(2.0f);
  for (const auto& l : pi_layers_) init(l, sqrt2);
  for (const auto& l : vf_layers_) init(l, sqrt2);
  init(action_head_, 0.01f);
  init(value_head_, 1.0f);
}

const float* ActorCriticPolicy::log_std() const {
  if (space_.discrete) throw std::logic_error("policy: log_std of a discrete policy");
  return params_.data() + log_std_offset_;
}

void ActorCriticPolicy::linear_into(const Layer& l, const float* x, int n, RowMatrix& out) const {
  ensure_size(out, n, l.out);
  const ConstMap xm(x, n, l.in);
  const ConstMap w(params_.data() + l.w, l.out, l.in);
  out.noalias() = xm * w.transpose();
  out.rowwise() += ConstRowVec(params_.data() + l.b, l.out);
}

void ActorCriticPolicy::run_mlp(const std::vector<Layer>& layers, const float* obs, int n,
                                std::vector<RowMatrix>& act) const {
  act.resize(layers.size());
  for (size_t i = 0; i < layers.size(); ++i) {
    linear_into(layers[i], i == 0 ? obs : act[i - 1].data(), n, act[i]);
    act[i] = act[i].array().tanh();
  }
}

void ActorCriticPolicy::forward(const float* obs, int n, PolicyWorkspace& ws) const {
  SerialEigen serial;
  run_mlp(pi_layers_, obs, n, ws.pi_act);
  linear_into(action_head_, ws.pi_act.back().data(), n, ws.head);
  run_mlp(vf_layers_, obs, n, ws.vf_act);
  linear_into(value_head_, ws.vf_act.back().data(), n, ws.value);
}

void ActorCriticPolicy::predict_values(const float* obs, int n, PolicyWorkspace& ws,
                                       float* out) const {
  SerialEigen serial;
  run_mlp(vf_layers_, obs, n, ws.vf_act);
  linear_into(value_head_, ws.vf_act.back().data(), n, ws.value);
  std::copy(ws.value.data(), ws.value.data() + n, out);
}

float ActorCriticPolicy::select_action(PolicyWorkspace& ws, int i, bool deterministic, Rng& rng,
                                       float* action) const {
  const int k = head_dim();
  const float* head = ws.head.data() + static_cast<size_t>(i) * k;
  if (space_.discrete) {
    if (ws.log_probs.rows() < ws.head.rows() || ws.log_probs.cols() != k)
      ws.log_probs.resize(ws.head.rows(), k);
    float* lp = ws.log_probs.data() + static_cast<size_t>(i) * k;
    categorical_log_softmax(head, k, lp);
    const int a = deterministic ? categorical_argmax(head, k) : categorical_sample(lp, k, rng);
    action[0] = static_cast<float>(a);
    return lp[a];
  }
  const float* ls = log_std();
  if (deterministic)
    std::copy(head, head + k, action);
  else
    gaussian_sample(head, ls, k, rng, action);
  return gaussian_log_prob(head, ls, action, k);
}

void ActorCriticPolicy::act(const float* obs, int n, bool deterministic, Rng& rng,
                            PolicyWorkspace& ws, float* actions, float* values,
                            float* log_probs) const {
  forward(obs, n, ws);
  for (int i = 0; i < n; ++i)
    log_probs[i] =
        select_action(ws, i, deterministic, rng, actions + static_cast<size_t>(i) * action_dim());
  std::copy(ws.value.data(), ws.value.data() + n, values);
}

void ActorCriticPolicy::evaluate_actions(const float* obs, const float* actions, int n,
                                         PolicyWorkspace& ws) const {
  forward(obs, n, ws);
  const int k = head_dim();
  ws.log_prob.resize(n);
  ws.entropy.resize(n);
  if (space_.discrete) {
    ensure_size(ws.log_probs, n, k);
    for (int i = 0; i < n; ++i) {
      float* lp = ws.log_probs.data() + static_cast<size_t>(i) * k;
      ws.entropy[i] = categorical_log_softmax(ws.head.data() + static_cast<size_t>(i) * k, k, lp);
      const int a = static_cast<int>(actions[i]);
      if (a < 0 || a >= k) throw std::out_of_range("policy: action index out of range");
      ws.log_prob[i] = lp[a];
    }
  } else {
    const float* ls = log_std();
    const float h = gaussian_entropy(ls, k);
    for (int i = 0; i < n; ++i) {
      ws.log_prob[i] = gaussian_log_prob(ws.head.data() + static_cast<size_t>(i) * k, ls,
                                         actions + static_cast<size_t>(i) * k, k);
      ws.entropy[i] = h;
    }
  }
}

void ActorCriticPolicy::backward_mlp(const std::vector<Layer>& hidden, const Layer& head,
                                     const float* obs, int n, std::vector<RowMatrix>& act,
                                     RowMatrix& d_out, RowMatrix& d_hidden, RowMatrix& d_tmp,
                                     float* grad) const {
  auto accumulate = [&](const Layer& l, const RowMatrix& dz, const float* input) {
    MutMap dw(grad + l.w, l.out, l.in);
    dw.noalias() += dz.transpose() * ConstMap(input, n, l.in);
    MutRowVec(grad + l.b, l.out) += dz.colwise().sum();
  };
  accumulate(head, d_out, act.back().data());
  ensure_size(d_hidden, n, head.in);
  d_hidden.noalias() = d_out * ConstMap(params_.data() + head.w, head.out, head.in);
  for (int i = static_cast<int>(hidden.size()) - 1; i >= 0; --i) {
    d_hidden.array() *= 1.0f - act[i].array().square();  // tanh'
    const Layer& l = hidden[i];
    accumulate(l, d_hidden, i == 0 ? obs : act[i - 1].data());
    if (i > 0) {
      ensure_size(d_tmp, n, l.in);
      d_tmp.noalias() = d_hidden * ConstMap(params_.data() + l.w, l.out, l.in);
      d_hidden.swap(d_tmp);
    }
  }
}

void ActorCriticPolicy::backward(const float* obs, const float* actions, int n, PolicyWorkspace& ws,
                                 const float* d_logp, const float* d_entropy, const float* d_value,
                                 float* grad) const {
  SerialEigen serial;
  const int k = head_dim();
  ensure_size(ws.d_head, n, k);
  if (space_.discrete) {
    for (int i = 0; i < n; ++i)
      categorical_backward(ws.log_probs.data() + static_cast<size_t>(i) * k, k,
                           static_cast<int>(actions[i]), ws.entropy[i], d_logp[i], d_entropy[i],
                           ws.d_head.data() + static_cast<size_t>(i) * k);
  } else {
    ws.d_head.setZero();
    const float* ls = log_std();
    for (int i = 0; i < n; ++i)
      gaussian_backward(ws.head.data() + static_cast<size_t>(i) * k, ls,
                        actions + static_cast<size_t>(i) * k, k, d_logp[i], d_entropy[i],
                        ws.d_head.data() + static_cast<size_t>(i) * k, grad + log_std_offset_);
  }
  backward_mlp(pi_layers_, action_head_, obs, n, ws.pi_act, ws.d_head, ws.d_hidden, ws.d_tmp, grad);
  ensure_size(ws.d_value, n, 1);
  std::copy(d_value, d_value + n, ws.d_value.data());
  backward_mlp(vf_layers_, value_head_, obs, n, ws.vf_act, ws.d_value, ws.d_hidden, ws.d_tmp, grad);
}

}  // namespace gwrl::rl
