// Finite-difference gradient check of every differentiable op and loss: a table of cases,
// each a function of some inputs; the analytic gradient of sum(f(x) * R) (R fixed random)
// must match central differences.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>

#include "nn/losses.h"
#include "nn/ops.h"

namespace gwrl::nn {
namespace {

// How a case draws its inputs: smooth ops take any value; kinked ops (relu, abs, clamp,
// min/max) take values at least 0.08 away from 0 and +-0.5; some need positives.
enum class Gen { kUniform, kAwayFromKinks, kPositive };

struct GradCase {
  std::string name;
  std::vector<Shape> shapes;
  std::function<Var(const std::vector<Var>&)> f;
  Gen gen = Gen::kUniform;
};

Tensor draw(const Shape& s, Gen gen, Rng& rng) {
  Tensor t(s);
  for (int64_t i = 0; i < t.numel(); ++i) {
    switch (gen) {
      case Gen::kUniform:
        t[i] = rng.uniform(-1.0f, 1.0f);
        break;
      case Gen::kPositive:
        t[i] = rng.uniform(0.5f, 1.5f);
        break;
      case Gen::kAwayFromKinks: {
        static const float levels[] = {-0.9f, -0.7f, -0.3f, -0.15f, 0.15f, 0.3f, 0.7f, 0.9f};
        t[i] = levels[rng.randint(0, 7)] + rng.uniform(-0.05f, 0.05f);
        break;
      }
    }
  }
  return t;
}

double weighted_sum(const Var& out, const Tensor& r) {
  double s = 0.0;
  for (int64_t i = 0; i < out.numel(); ++i) s += static_cast<double>(out.value()[i]) * r[i];
  return s;
}

void check_case(const GradCase& c) {
  SCOPED_TRACE(c.name);
  Rng rng(1234);
  std::vector<Tensor> inputs;
  for (const Shape& s : c.shapes) inputs.push_back(draw(s, c.gen, rng));

  std::vector<Var> vars;
  for (const Tensor& t : inputs) vars.emplace_back(t, true);
  Var out = c.f(vars);
  Tensor r = Tensor::uniform(out.shape(), -1.0f, 1.0f, rng);
  Var loss = sum(mul(out, Var(r)));
  loss.backward();

  const float eps = 1e-2f;
  for (size_t k = 0; k < inputs.size(); ++k) {
    ASSERT_TRUE(vars[k].has_grad()) << "input " << k << " got no gradient";
    for (int64_t j = 0; j < inputs[k].numel(); ++j) {
      auto eval = [&](float delta) {
        NoGradGuard guard;
        std::vector<Var> probe;
        for (size_t m = 0; m < inputs.size(); ++m) {
          Tensor t = inputs[m];
          if (m == k) t[j] += delta;
          probe.emplace_back(std::move(t), false);
        }
        return weighted_sum(c.f(probe), r);
      };
      const double numeric = (eval(eps) - eval(-eps)) / (2.0 * eps);
      const double analytic = vars[k].grad()[j];
      EXPECT_NEAR(analytic, numeric, 2e-3 + 1e-2 * std::fabs(numeric))
          << "input " << k << " element " << j;
    }
  }
}

std::vector<int> labels(std::initializer_list<int> v) { return std::vector<int>(v); }

std::vector<GradCase> cases() {
  using V = const std::vector<Var>&;
  std::vector<GradCase> t;
  // broadcasting binary ops
  t.push_back({"add same", {{2, 3}, {2, 3}}, [](V x) { return add(x[0], x[1]); }});
  t.push_back({"add [2,3,4]+[3,1]", {{2, 3, 4}, {3, 1}}, [](V x) { return x[0] + x[1]; }});
  t.push_back({"add [4]+[2,3,4]", {{4}, {2, 3, 4}}, [](V x) { return x[0] + x[1]; }});
  t.push_back({"add scalar-shape", {{}, {2, 3}}, [](V x) { return x[0] + x[1]; }});
  t.push_back({"sub [2,1,3]-[4,1]", {{2, 1, 3}, {4, 1}}, [](V x) { return x[0] - x[1]; }});
  t.push_back({"mul [2,3]*[1,3]", {{2, 3}, {1, 3}}, [](V x) { return x[0] * x[1]; }});
  t.push_back(
      {"mul [2,3,2,2]*[1,3,1,1]", {{2, 3, 2, 2}, {1, 3, 1, 1}}, [](V x) { return x[0] * x[1]; }});
  t.push_back({"div [2,3]/[3]", {{2, 3}, {3}}, [](V x) { return x[0] / x[1]; }, Gen::kPositive});
  t.push_back({"div [3]/[2,3]", {{3}, {2, 3}}, [](V x) { return x[0] / x[1]; }, Gen::kPositive});
  t.push_back({"minimum",
               {{3, 4}},
               [](V x) { return minimum(x[0], x[0] * 0.5f + 0.2f); },
               Gen::kAwayFromKinks});
  t.push_back({"maximum broadcast",
               {{3, 4}, {4}},
               [](V x) { return maximum(x[0], x[1] + 0.03f); },
               Gen::kAwayFromKinks});
  // scalar and unary ops
  t.push_back({"add_scalar", {{5}}, [](V x) { return x[0] + 2.0f; }});
  t.push_back({"mul_scalar", {{5}}, [](V x) { return 3.0f * x[0]; }});
  t.push_back({"rsub_scalar", {{5}}, [](V x) { return 1.0f - x[0]; }});
  t.push_back({"rdiv_scalar", {{5}}, [](V x) { return 2.0f / x[0]; }, Gen::kPositive});
  t.push_back({"div_scalar", {{5}}, [](V x) { return x[0] / 4.0f; }});
  t.push_back({"pow_scalar", {{5}}, [](V x) { return pow_scalar(x[0], 1.7f); }, Gen::kPositive});
  t.push_back({"neg", {{5}}, [](V x) { return -x[0]; }});
  t.push_back({"exp", {{2, 3}}, [](V x) { return exp(x[0]); }});
  t.push_back({"log", {{2, 3}}, [](V x) { return log(x[0]); }, Gen::kPositive});
  t.push_back({"relu", {{3, 4}}, [](V x) { return relu(x[0]); }, Gen::kAwayFromKinks});
  t.push_back({"tanh", {{3, 4}}, [](V x) { return tanh(x[0]); }});
  t.push_back({"sigmoid", {{3, 4}}, [](V x) { return sigmoid(x[0]); }});
  t.push_back({"square", {{3, 4}}, [](V x) { return square(x[0]); }});
  t.push_back({"sqrt", {{3, 4}}, [](V x) { return sqrt(x[0]); }, Gen::kPositive});
  t.push_back({"abs", {{3, 4}}, [](V x) { return abs(x[0]); }, Gen::kAwayFromKinks});
  t.push_back(
      {"clamp", {{3, 4}}, [](V x) { return clamp(x[0], -0.5f, 0.5f); }, Gen::kAwayFromKinks});
  // reductions
  t.push_back({"sum all", {{2, 3, 4}}, [](V x) { return sum(x[0]); }});
  t.push_back({"mean all", {{2, 3, 4}}, [](V x) { return mean(x[0]); }});
  t.push_back({"sum axis 1", {{2, 3, 4}}, [](V x) { return sum(x[0], 1); }});
  t.push_back({"sum axis -1 keepdim", {{2, 3, 4}}, [](V x) { return sum(x[0], -1, true); }});
  t.push_back({"mean axis 0", {{2, 3, 4}}, [](V x) { return mean(x[0], 0); }});
  t.push_back({"softmax last", {{3, 5}}, [](V x) { return softmax(x[0], -1); }});
  t.push_back({"softmax middle", {{2, 3, 4}}, [](V x) { return softmax(x[0], 1); }});
  t.push_back({"log_softmax last", {{3, 5}}, [](V x) { return log_softmax(x[0], 1); }});
  t.push_back({"log_softmax axis 0", {{3, 5}}, [](V x) { return log_softmax(x[0], 0); }});
  t.push_back({"l2_normalize rows", {{3, 4}}, [](V x) { return l2_normalize(x[0], 1); }});
  t.push_back({"l2_normalize axis 0", {{3, 4}}, [](V x) { return l2_normalize(x[0], 0); }});
  // linear algebra
  t.push_back({"matmul", {{3, 4}, {4, 2}}, [](V x) { return matmul(x[0], x[1]); }});
  t.push_back({"linear bias", {{3, 4}, {2, 4}, {2}}, [](V x) { return linear(x[0], x[1], x[2]); }});
  t.push_back({"linear no bias", {{3, 4}, {2, 4}}, [](V x) { return linear(x[0], x[1]); }});
  t.push_back({"transpose", {{3, 4}}, [](V x) { return transpose(x[0]); }});
  // shape ops
  t.push_back({"concat axis 0", {{2, 3}, {1, 3}}, [](V x) { return concat({x[0], x[1]}, 0); }});
  t.push_back({"concat axis 1", {{2, 3}, {2, 2}, {2, 1}}, [](V x) {
                 return concat({x[0], x[1], x[2]}, 1);
               }});
  t.push_back({"slice", {{3, 5}}, [](V x) { return slice(x[0], 1, 1, 4); }});
  t.push_back({"reshape", {{2, 6}}, [](V x) { return reshape(x[0], {3, -1}); }});
  t.push_back({"flatten", {{2, 2, 3}}, [](V x) { return flatten(x[0]); }});
  t.push_back({"pad2d", {{1, 2, 3, 3}}, [](V x) { return pad2d(x[0], 1, 0, 2, 1); }});
  t.push_back({"pick", {{3, 4}}, [](V x) { return pick(x[0], labels({2, 0, 3})); }});
  // convolutions
  t.push_back({"conv2d s1 p1 bias", {{2, 3, 5, 5}, {4, 3, 3, 3}, {4}}, [](V x) {
                 return conv2d(x[0], x[1], x[2], 1, 1);
               }});
  t.push_back({"conv2d s2 p0 no bias", {{2, 2, 6, 5}, {3, 2, 2, 3}}, [](V x) {
                 return conv2d(x[0], x[1], Var(), 2, 0);
               }});
  t.push_back({"conv2d k4 s2 p1", {{1, 2, 6, 6}, {2, 2, 4, 4}}, [](V x) {
                 return conv2d(x[0], x[1], Var(), 2, 1);
               }});
  t.push_back({"convT s1 p0 bias", {{2, 3, 3, 3}, {3, 2, 3, 3}, {2}}, [](V x) {
                 return conv_transpose2d(x[0], x[1], x[2], 1, 0, 0);
               }});
  t.push_back({"convT k4 s2 p1 op1", {{1, 2, 3, 3}, {2, 3, 4, 4}, {3}}, [](V x) {
                 return conv_transpose2d(x[0], x[1], x[2], 2, 1, 1);
               }});
  t.push_back({"convT k3 s3 p1 op2 no bias", {{2, 2, 2, 3}, {2, 1, 3, 3}}, [](V x) {
                 return conv_transpose2d(x[0], x[1], Var(), 3, 1, 2);
               }});
  t.push_back({"convT k8 from 1x1", {{2, 3, 1, 1}, {3, 2, 8, 8}}, [](V x) {
                 return conv_transpose2d(x[0], x[1], Var(), 1, 0, 0);
               }});
  // batch norm (training mode uses batch statistics; eval uses fixed running stats)
  t.push_back({"batch_norm train [N,C]", {{5, 3}, {3}, {3}}, [](V x) {
                 Tensor rm = Tensor::zeros({3}), rv = Tensor::ones({3});
                 return batch_norm(x[0], x[1], x[2], rm, rv, true);
               }});
  t.push_back({"batch_norm train [N,C,H,W]", {{2, 3, 2, 3}, {3}, {3}}, [](V x) {
                 Tensor rm = Tensor::zeros({3}), rv = Tensor::ones({3});
                 return batch_norm(x[0], x[1], x[2], rm, rv, true);
               }});
  t.push_back({"batch_norm train no affine", {{4, 2, 2, 2}}, [](V x) {
                 Tensor rm = Tensor::zeros({2}), rv = Tensor::ones({2});
                 return batch_norm(x[0], Var(), Var(), rm, rv, true);
               }});
  t.push_back({"batch_norm eval", {{3, 2, 2, 2}, {2}, {2}}, [](V x) {
                 Tensor rm = Tensor::from_data({2}, {0.1f, -0.2f}),
                        rv = Tensor::from_data({2}, {0.5f, 2.0f});
                 return batch_norm(x[0], x[1], x[2], rm, rv, false);
               }});
  // losses
  t.push_back({"mse_loss", {{3, 4}, {3, 4}}, [](V x) { return mse_loss(x[0], x[1]); }});
  t.push_back({"sse_loss", {{3, 4}, {3, 4}}, [](V x) { return sse_loss(x[0], x[1]); }});
  t.push_back({"gaussian_kl_standard", {{3, 4}, {3, 4}}, [](V x) {
                 return gaussian_kl_standard(x[0], x[1]);
               }});
  t.push_back({"gaussian_kl", {{3, 4}, {3, 4}, {3, 4}, {3, 4}}, [](V x) {
                 return gaussian_kl(x[0], x[1], x[2], x[3]);
               }});
  t.push_back({"nll_loss", {{3, 4}}, [](V x) {
                 return nll_loss(log_softmax(x[0], 1), labels({1, 3, 0}));
               }});
  t.push_back({"cross_entropy", {{4, 3}}, [](V x) {
                 return cross_entropy(x[0], labels({0, 2, 1, 1}));
               }});
  t.push_back(
      {"clip_loss", {{4, 3}, {4, 3}}, [](V x) { return clip_loss(x[0], x[1], 1.0f / 0.07f); }});
  t.push_back({"categorical_log_prob", {{3, 4}}, [](V x) {
                 return categorical_log_prob(x[0], labels({3, 1, 0}));
               }});
  t.push_back({"categorical_entropy", {{3, 4}}, [](V x) { return categorical_entropy(x[0]); }});
  t.push_back({"gaussian_log_prob", {{3, 2}, {2}}, [](V x) {
                 Tensor a = Tensor::from_data({3, 2}, {0.1f, -0.3f, 0.5f, 0.2f, -0.7f, 0.9f});
                 return gaussian_log_prob(x[0], x[1], a);
               }});
  t.push_back({"gaussian_entropy", {{3}}, [](V x) { return gaussian_entropy(x[0], 4); }});
  // a value reached through several paths accumulates every contribution
  t.push_back({"reuse x*x+tanh(x)", {{3, 3}}, [](V x) { return x[0] * x[0] + tanh(x[0]); }});
  t.push_back({"reuse W twice (cycle)", {{2, 3}, {3, 3}}, [](V x) {
                 return linear(tanh(linear(x[0], x[1])), x[1]);
               }});
  t.push_back({"reuse matmul(W, W)", {{3, 3}}, [](V x) { return matmul(x[0], x[0]); }});
  return t;
}

TEST(GradCheck, EveryOpMatchesFiniteDifferences) {
  for (const GradCase& c : cases()) check_case(c);
}

}  // namespace
}  // namespace gwrl::nn
