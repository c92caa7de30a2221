// rl's fused actor-critic (rl/policy.cpp) and its flat Adam / RMSprop (rl/flat_optimizer.cpp)
// against the same network built from nn's autodiff ops and nn::Adam / nn::RMSprop, on the
// same weights and batch: forward values, log-probabilities and entropies, the gradient of
// a weighted sum of them (as the PPO and A2C losses use it), and a few optimiser steps.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <numbers>

#include "nn/ops.h"
#include "nn/optim.h"
#include "rl/flat_optimizer.h"
#include "rl/policy.h"

using namespace gwrl;
using nn::Var;

namespace {

constexpr int kObs = 5, kBatch = 9;

// The policy's parameters as nn leaves, by SB3 name.
std::map<std::string, Var> leaves(const rl::ActorCriticPolicy& p) {
  std::map<std::string, Var> out;
  for (const auto& info : p.param_info()) {
    std::vector<float> v(p.params().begin() + long(info.offset),
                         p.params().begin() + long(info.offset + info.size));
    out[info.name] =
        Var(nn::Tensor::from_data(nn::Shape(info.shape.begin(), info.shape.end()), v), true);
  }
  return out;
}

Var mlp(std::map<std::string, Var>& w, const std::string& prefix, size_t layers, Var x) {
  for (size_t i = 0; i < layers; ++i) {
    const std::string l = prefix + "." + std::to_string(2 * i);
    x = nn::tanh(nn::linear(x, w[l + ".weight"], w[l + ".bias"]));
  }
  return x;
}

struct NnOutputs {
  Var head, value, log_prob, entropy;  // [n, k], [n, 1], [n], [n]
};

NnOutputs nn_forward(const rl::ActorCriticPolicy& p, std::map<std::string, Var>& w, const Var& obs,
                     const std::vector<float>& actions) {
  const auto& cfg = p.config();
  NnOutputs o;
  o.head = nn::linear(mlp(w, "mlp_extractor.policy_net", cfg.pi_hidden.size(), obs),
                      w["action_net.weight"], w["action_net.bias"]);
  o.value = nn::linear(mlp(w, "mlp_extractor.value_net", cfg.vf_hidden.size(), obs),
                       w["value_net.weight"], w["value_net.bias"]);
  const int n = int(obs.dim(0)), k = p.head_dim();
  if (p.action_space().discrete) {
    const Var lp = nn::log_softmax(o.head, 1);
    std::vector<int> index;
    for (float a : actions) index.push_back(int(a));
    o.log_prob = nn::pick(lp, index);
    o.entropy = nn::neg(nn::sum(nn::exp(lp) * lp, 1));
  } else {
    const Var a(nn::Tensor::from_data({n, k}, actions));
    const Var log_std = nn::reshape(w["log_std"], {1, k});
    const Var z = (a - o.head) / nn::exp(log_std);
    const float half_log_2pi = 0.5f * std::log(2.0f * std::numbers::pi_v<float>);
    o.log_prob = nn::sum(-0.5f * nn::square(z) - log_std - half_log_2pi, 1);
    const Var h = nn::sum(log_std + (0.5f + half_log_2pi));  // the same for every row
    o.entropy = nn::mul(Var(nn::Tensor::ones({n})), h);
  }
  return o;
}

std::vector<float> random_vector(size_t n, Rng& rng) {
  std::vector<float> v(n);
  for (auto& x : v) x = float(rng.normal());
  return v;
}

void expect_near(const float* a, const float* b, size_t n, float tol, const std::string& what) {
  for (size_t i = 0; i < n; ++i)
    ASSERT_NEAR(a[i], b[i], tol * (1 + std::fabs(b[i]))) << what << "[" << i << "]";
}

// The nn gradient of every parameter, laid out like the policy's flat vector.
std::vector<float> flat_grad(const rl::ActorCriticPolicy& p, std::map<std::string, Var>& w) {
  std::vector<float> g(p.num_params(), 0.0f);
  for (const auto& info : p.param_info())
    if (w[info.name].has_grad())
      std::copy_n(w[info.name].grad().data(), info.size, g.begin() + long(info.offset));
  return g;
}

void check_policy(const envs::ActionSpace& space) {
  rl::PolicyConfig cfg = rl::ppo_defaults().policy;
  cfg.pi_hidden = {7, 6};
  cfg.vf_hidden = {8};
  cfg.log_std_init = -0.3f;
  Rng rng(11);
  rl::ActorCriticPolicy policy(kObs, space, cfg, rng);
  const std::vector<float> obs = random_vector(size_t(kBatch) * kObs, rng);
  std::vector<float> actions(size_t(kBatch) * policy.action_dim());
  for (size_t i = 0; i < actions.size(); ++i)
    actions[i] = space.discrete ? float(rng.randint(0, space.n - 1)) : float(rng.normal());
  const std::vector<float> d_logp = random_vector(kBatch, rng), d_ent = random_vector(kBatch, rng),
                           d_value = random_vector(kBatch, rng);

  // Forward.
  rl::PolicyWorkspace ws;
  policy.evaluate_actions(obs.data(), actions.data(), kBatch, ws);
  auto w = leaves(policy);
  const Var x(nn::Tensor::from_data({kBatch, kObs}, obs));
  const NnOutputs o = nn_forward(policy, w, x, actions);
  expect_near(ws.head.data(), o.head.value().data(), size_t(kBatch) * policy.head_dim(), 1e-5f,
              "head");
  expect_near(ws.value.data(), o.value.value().data(), kBatch, 1e-5f, "value");
  expect_near(ws.log_prob.data(), o.log_prob.value().data(), kBatch, 1e-5f, "log_prob");
  expect_near(ws.entropy.data(), o.entropy.value().data(), kBatch, 1e-5f, "entropy");

  // Gradients of sum_i d_logp[i] logp_i + d_ent[i] H_i + d_value[i] V_i.
  auto weights = [](const std::vector<float>& v) {
    return Var(nn::Tensor::from_data({kBatch}, v));
  };
  const Var loss = nn::sum(o.log_prob * weights(d_logp)) + nn::sum(o.entropy * weights(d_ent)) +
                   nn::sum(nn::reshape(o.value, {kBatch}) * weights(d_value));
  loss.backward();
  std::vector<float> grad(policy.num_params(), 0.0f);
  policy.backward(obs.data(), actions.data(), kBatch, ws, d_logp.data(), d_ent.data(),
                  d_value.data(), grad.data());
  const std::vector<float> expected = flat_grad(policy, w);
  for (const auto& info : policy.param_info())
    expect_near(grad.data() + info.offset, expected.data() + info.offset, info.size, 1e-4f,
                info.name);

  // Three optimiser steps on these gradients: FlatOptimizer against nn's, parameter by parameter.
  for (const auto kind : {rl::FlatOptimizer::Kind::adam, rl::FlatOptimizer::Kind::rmsprop}) {
    SCOPED_TRACE(kind == rl::FlatOptimizer::Kind::adam ? "adam" : "rmsprop");
    rl::FlatOptimizer::Options fo;
    fo.kind = kind;
    rl::FlatOptimizer flat(policy.num_params(), fo);
    rl::AlignedFloats params = policy.params();
    auto nw = leaves(policy);
    std::vector<Var> list;
    for (const auto& info : policy.param_info()) list.push_back(nw[info.name]);
    const float lr = 3e-3f;
    std::unique_ptr<nn::Optimizer> opt;
    if (kind == rl::FlatOptimizer::Kind::adam) {
      nn::AdamOptions a;
      a.lr = lr;
      a.eps = float(fo.eps);
      opt = std::make_unique<nn::Adam>(list, a);
    } else {
      nn::RmspropOptions r;
      r.lr = lr;
      r.alpha = float(fo.alpha);
      r.eps = float(fo.eps);
      opt = std::make_unique<nn::RMSprop>(list, r);
    }
    for (int step = 0; step < 3; ++step) {
      std::vector<float> g = expected;
      for (auto& v : g) v *= float(step + 1);  // a different gradient each step
      flat.step(params.data(), g.data(), lr);
      for (const auto& info : policy.param_info()) {
        Var& p = nw[info.name];
        p.mutable_grad() = nn::Tensor::from_data(
            p.shape(), std::vector<float>(g.begin() + long(info.offset),
                                          g.begin() + long(info.offset + info.size)));
      }
      opt->step();
    }
    for (const auto& info : policy.param_info())
      expect_near(params.data() + info.offset, nw[info.name].value().data(), info.size, 1e-6f,
                  info.name);
  }
}

}  // namespace

TEST(PolicyVsNn, DiscreteForwardGradientsAndOptimisers) { check_policy({true, 4}); }

TEST(PolicyVsNn, GaussianForwardGradientsAndOptimisers) { check_policy({false, 2, -1.0f, 1.0f}); }
