// SB3's ActorCriticPolicy ("MlpPolicy") for vector observations: the features are the
// observation itself (FlattenExtractor), separate actor and critic tanh MLPs, a linear
// action head (Categorical logits or Gaussian mean, with a state-independent log_std) and
// a linear value head. Forward and backward are hand-fused Eigen kernels on one flat
// parameter vector, so a rollout step or a minibatch costs a few GEMMs and no allocation.
#pragma once

#include <Eigen/Core>
#include <Eigen/StdVector>
#include <cstdint>
#include <string>
#include <vector>

#include "envs/env.h"
#include "rl/rl_config.h"
#include "util/rng.h"

namespace gwrl::rl {

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
// Float arrays on Eigen's maximal alignment. Eigen's kernels peel unaligned heads, which
// changes rounding with the address; a fixed alignment makes runs bit-reproducible.
using AlignedFloats = std::vector<float, Eigen::aligned_allocator<float>>;

// One named parameter inside the flat vector (names follow SB3's state_dict).
struct ParamInfo {
  std::string name;            // "mlp_extractor.policy_net.0.weight", "log_std", ...
  std::vector<int64_t> shape;  // [out, in] for weights, [out] for biases
  size_t offset = 0, size = 0;
};

// Activations of one batch, reused between calls (resized only when n grows).
struct PolicyWorkspace {
  std::vector<RowMatrix> pi_act, vf_act;  // post-tanh hidden activations, [n, h_i]
  RowMatrix head;                         // [n, head_dim]: logits or Gaussian mean
  RowMatrix value;                        // [n, 1]
  RowMatrix log_probs;                    // [n, n_actions] (discrete only)
  std::vector<float> entropy, log_prob;   // [n]
  RowMatrix d_head, d_value, d_hidden, d_tmp;
};

class ActorCriticPolicy {
 public:
  // Orthogonal init (gains sqrt(2) hidden, 0.01 action head, 1 value head, zero biases)
  // from `init_rng` when config.ortho_init, else PyTorch's default Linear init.
  ActorCriticPolicy(int obs_dim, const envs::ActionSpace& space, const PolicyConfig& config,
                    Rng& init_rng);

  int obs_dim() const { return obs_dim_; }
  const envs::ActionSpace& action_space() const { return space_; }
  const PolicyConfig& config() const { return config_; }
  int head_dim() const { return space_.n; }                          // logits or mean
  int action_dim() const { return space_.discrete ? 1 : space_.n; }  // stored per action

  AlignedFloats& params() { return params_; }
  const AlignedFloats& params() const { return params_; }
  const std::vector<ParamInfo>& param_info() const { return info_; }
  size_t num_params() const { return params_.size(); }

  // Forward of n observations [n, obs_dim]: ws.head, ws.value.
  void forward(const float* obs, int n, PolicyWorkspace& ws) const;
  // Values only (critic), out [n].
  void predict_values(const float* obs, int n, PolicyWorkspace& ws, float* out) const;
  // Picks actions [n, action_dim] (discrete: the index as a float) with their values and
  // log-probabilities; deterministic = argmax / mean. Actions are not clipped here.
  void act(const float* obs, int n, bool deterministic, Rng& rng, PolicyWorkspace& ws,
           float* actions, float* values, float* log_probs) const;
  // After forward: the action of row i of the batch, drawn with `rng` (or argmax / mean);
  // returns its log-probability.
  float select_action(PolicyWorkspace& ws, int i, bool deterministic, Rng& rng,
                      float* action) const;
  // SB3 evaluate_actions: forward, then ws.log_prob, ws.entropy, ws.value for `actions`.
  void evaluate_actions(const float* obs, const float* actions, int n, PolicyWorkspace& ws) const;
  // After evaluate_actions on the same batch: adds to grad [num_params] the gradient of
  // sum_i (d_logp[i] * log_prob_i + d_entropy[i] * entropy_i + d_value[i] * value_i).
  void backward(const float* obs, const float* actions, int n, PolicyWorkspace& ws,
                const float* d_logp, const float* d_entropy, const float* d_value,
                float* grad) const;

  // The Gaussian log-std parameter [head_dim] (continuous only).
  const float* log_std() const;

 private:
  struct Layer {
    int in, out;
    size_t w, b;  // offsets into params_
  };
  void add_mlp(const std::string& prefix, const std::vector<int>& hidden,
               std::vector<Layer>& layers);
  Layer add_linear(const std::string& name, int in, int out);
  void run_mlp(const std::vector<Layer>& layers, const float* obs, int n,
               std::vector<RowMatrix>& act) const;
  void linear_into(const Layer& l, const float* x, int n, RowMatrix& out) const;
  void backward_mlp(const std::vector<Layer>& hidden, const Layer& head, const float* obs, int n,
                    std::vector<RowMatrix>& act, RowMatrix& d_out, RowMatrix& d_hidden,
                    RowMatrix& d_tmp, float* grad) const;
  void init_params(Rng& rng);

  int obs_dim_;
  envs::ActionSpace space_;
  PolicyConfig config_;
  AlignedFloats params_;
  std::vector<ParamInfo> info_;
  std::vector<Layer> pi_layers_, vf_layers_;
  Layer action_head_{}, value_head_{};
  size_t log_std_offset_ = 0;
};

// nn::orthogonal (torch.nn.init.orthogonal_) on a row-major [rows, cols] matrix of the flat
// parameter vector: the same draws as on an nn::Tensor.
void orthogonal_init(float* w, int rows, int cols, float gain, Rng& rng);

}  // namespace gwrl::rl
