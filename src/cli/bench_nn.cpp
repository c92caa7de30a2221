// `gwrl bench nn`: throughput of the nn library on this machine, as one JSON object.
// Cases: a 1024x1024 float GEMM (the roof) and a full training step (forward, backward,
// Adam) of the Simple Shapes VAE of docs/design.md section 4 at several widths, built here
// directly from nn ops so src/nn stays free of model code. bench/torch_vae.py times the
// same VAE in PyTorch with the same FLOP convention (see forward_macs below).
#include "cli/bench_nn.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "cli/command.h"
#include "nn/autodiff.h"
#include "nn/ops.h"
#include "nn/optim.h"
#include "nn/tensor.h"
#include "nn/threads.h"
#include "util/args.h"
#include "util/rng.h"

namespace gwrl::cli {

// ---- registry and shared helpers -------------------------------------------------------
namespace {
std::vector<BenchCase>& registry() {
  static std::vector<BenchCase> r;
  return r;
}
}  // namespace

void register_bench_case(BenchCase bench_case) { registry().push_back(std::move(bench_case)); }

std::vector<BenchCase> bench_cases() {
  auto cases = registry();
  std::sort(cases.begin(), cases.end(), [](const BenchCase& a, const BenchCase& b) {
    return a.order != b.order ? a.order < b.order : a.name < b.name;
  });
  return cases;
}

Timing time_repeated(const BenchSettings& settings, const std::function<void()>& step) {
  using clock = std::chrono::steady_clock;
  step();  // warm-up: first-touch allocations, lazily built state
  std::vector<double> times;
  const auto start = clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(clock::now() - start).count(); };
  while (static_cast<int>(times.size()) < settings.max_steps &&
         (static_cast<int>(times.size()) < settings.min_steps || elapsed() < settings.min_seconds)) {
    const auto t0 = clock::now();
    step();
    times.push_back(std::chrono::duration<double>(clock::now() - t0).count());
  }
  std::sort(times.begin(), times.end());
  return {times.front(), times[times.size() / 2], static_cast<int>(times.size())};
}

double peak_rss_mib() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;  // kB
  return -1.0;
}

bool reset_peak_rss() {
  std::ofstream clear("/proc/self/clear_refs");
  clear << "5";  // "5" resets VmHWM to the current RSS (Linux >= 4.0)
  clear.flush();
  return static_cast<bool>(clear);
}

namespace {

using nn::Shape;
using nn::Tensor;
using nn::Var;

// ---- GEMM: the roof (nn::matmul, i.e. Eigen's GEMM plus one output allocation) ---------
void bench_gemm(const BenchSettings& settings, nlohmann::json& out) {
  const int64_t n = 1024;
  Rng rng(1);
  const Var a(Tensor::randn({n, n}, rng)), b(Tensor::randn({n, n}, rng));
  BenchSettings s = settings;
  s.min_steps = 10;
  s.min_seconds = 1.0;
  s.max_steps = 50;
  nn::NoGradGuard no_grad;
  float sink = 0.0f;
  const Timing t = time_repeated(s, [&] { sink += nn::matmul(a, b).value()[0]; });
  if (!std::isfinite(sink)) throw std::runtime_error("bench gemm: non-finite product");
  out["gemm_gflops"] = 2.0 * double(n) * n * n / t.best_s / 1e9;
}

// ---- the Simple Shapes VAE (docs/design.md section 4) -----------------------------
constexpr int kLatent = 12;
constexpr float kBeta = 0.1f;

// PyTorch's default init scale (kaiming_uniform with a = sqrt(5) gives bound 1/sqrt(fan_in)).
Var param(Shape shape, int64_t fan_in, Rng& rng) {
  const float bound = 1.0f / std::sqrt(float(fan_in));
  return Var(Tensor::uniform(std::move(shape), -bound, bound, rng), true);
}

struct BatchNormState {
  Var gamma, beta;
  Tensor running_mean, running_var;
  explicit BatchNormState(int64_t c)
      : gamma(Tensor::ones({c}), true), beta(Tensor::zeros({c}), true),
        running_mean(Tensor::zeros({c})), running_var(Tensor::ones({c})) {}
  Var operator()(const Var& x) {
    return nn::batch_norm(x, gamma, beta, running_mean, running_var, true, 0.1f, 1e-5f);
  }
};

class BenchVae {
 public:
  BenchVae(int64_t w, Rng& rng) : w_(w) {
    const int64_t chans[5] = {3, w / 8, w / 4, w / 2, w};
    for (int i = 0; i < 4; ++i) {
      enc_w_.push_back(param({chans[i + 1], chans[i], 4, 4}, chans[i] * 16, rng));
      enc_bn_.emplace_back(chans[i + 1]);
    }
    mu_w_ = param({kLatent, 4 * w}, 4 * w, rng);
    mu_b_ = param({kLatent}, 4 * w, rng);
    logvar_w_ = param({kLatent, 4 * w}, 4 * w, rng);
    logvar_b_ = param({kLatent}, 4 * w, rng);
    // ConvTranspose weights are [C_in, C_out, k, k]; torch's fan_in for them is C_out*k*k.
    const int64_t dec[4] = {kLatent, w, w / 2, w / 4};
    const int64_t k[3] = {8, 4, 4};
    for (int i = 0; i < 3; ++i) {
      dec_w_.push_back(param({dec[i], dec[i + 1], k[i], k[i]}, dec[i + 1] * k[i] * k[i], rng));
      dec_b_.push_back(param({dec[i + 1]}, dec[i + 1] * k[i] * k[i], rng));
      dec_bn_.emplace_back(dec[i + 1]);
    }
    out_w_ = param({3, w / 4, 4, 4}, w / 4 * 16, rng);
    out_b_ = param({3}, w / 4 * 16, rng);
  }

  // Mean over the batch of 0.5 * SSE + beta * KL(q || N(0, I)); x [N, 3, 32, 32].
  Var loss(const Var& x, Rng& rng) {
    Var h = x;
    for (int i = 0; i < 4; ++i) h = nn::relu(enc_bn_[i](nn::conv2d(h, enc_w_[i], Var(), 2, 1)));
    h = nn::flatten(h);  // [N, 4w]
    Var mu = nn::linear(h, mu_w_, mu_b_), logvar = nn::linear(h, logvar_w_, logvar_b_);
    const int64_t n = x.dim(0);
    Var noise(Tensor::randn({n, kLatent}, rng));
    Var z = mu + nn::exp(logvar * 0.5f) * noise;
    Var d = nn::reshape(z, {n, kLatent, 1, 1});
    d = nn::relu(dec_bn_[0](nn::conv_transpose2d(d, dec_w_[0], dec_b_[0], 1, 0)));  // 8x8
    d = nn::relu(dec_bn_[1](nn::conv_transpose2d(d, dec_w_[1], dec_b_[1], 2, 1)));  // 16x16
    d = nn::relu(dec_bn_[2](nn::conv_transpose2d(d, dec_w_[2], dec_b_[2], 2, 1)));  // 32x32
    d = nn::pad2d(d, 0, 1, 0, 1);                                                     // 33x33
    Var recon = nn::sigmoid(nn::conv2d(d, out_w_, out_b_, 1, 1));                     // 32x32
    Var sse = nn::sum(nn::square(recon - x)) * 0.5f;
    Var kl = nn::sum(1.0f + logvar - nn::square(mu) - nn::exp(logvar)) * -0.5f;
    return (sse + kl * kBeta) / float(n);
  }

  std::vector<Var> parameters() const {
    std::vector<Var> p = {mu_w_, mu_b_, logvar_w_, logvar_b_, out_w_, out_b_};
    for (const auto& v : enc_w_) p.push_back(v);
    for (const auto& v : dec_w_) p.push_back(v);
    for (const auto& v : dec_b_) p.push_back(v);
    for (const auto& bn : enc_bn_) p.insert(p.end(), {bn.gamma, bn.beta});
    for (const auto& bn : dec_bn_) p.insert(p.end(), {bn.gamma, bn.beta});
    return p;
  }

  // Multiply-adds per sample of the conv / conv-transpose / linear layers of one forward
  // pass (BN, ReLU, sigmoid and the loss are not counted).
  double forward_macs() const {
    auto conv = [](double cin, double cout, double k, double out_hw) {
      return out_hw * out_hw * cout * cin * k * k;
    };
    auto convt = [](double cin, double cout, double k, double in_hw) {
      return in_hw * in_hw * cin * cout * k * k;
    };
    const double w = double(w_);
    return conv(3, w / 8, 4, 16) + conv(w / 8, w / 4, 4, 8) + conv(w / 4, w / 2, 4, 4) +
           conv(w / 2, w, 4, 2) + 2 * (4 * w * kLatent) + convt(kLatent, w, 8, 1) +
           convt(w, w / 2, 4, 8) + convt(w / 2, w / 4, 4, 16) + conv(w / 4, 3, 4, 32);
  }

 private:
  int64_t w_;
  std::vector<Var> enc_w_, dec_w_, dec_b_;
  std::vector<BatchNormState> enc_bn_, dec_bn_;
  Var mu_w_, mu_b_, logvar_w_, logvar_b_, out_w_, out_b_;
};

void bench_vae_train(int64_t width, const BenchSettings& settings, nlohmann::json& out) {
  const bool reset = reset_peak_rss();
  Rng rng(7);
  BenchVae vae(width, rng);
  nn::AdamOptions options;
  options.lr = 1e-3f;
  nn::Adam adam(vae.parameters(), options);
  const Var x(Tensor::uniform({settings.batch, 3, 32, 32}, 0.0f, 1.0f, rng));
  float last_loss = 0.0f;
  using clock = std::chrono::steady_clock;
  auto seconds = [](clock::time_point a, clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
  };
  std::vector<std::array<double, 3>> phases;  // forward, backward, optimiser per call
  const Timing t = time_repeated(settings, [&] {
    const auto t0 = clock::now();
    adam.zero_grad();
    Var loss = vae.loss(x, rng);
    const auto t1 = clock::now();
    loss.backward();
    const auto t2 = clock::now();
    adam.step();
    const auto t3 = clock::now();
    last_loss = loss.item();
    phases.push_back({seconds(t0, t1), seconds(t1, t2), seconds(t2, t3)});
  });
  if (!std::isfinite(last_loss))
    throw std::runtime_error("bench vae w" + std::to_string(width) + ": loss is not finite");
  const std::string key = "vae_ss_w" + std::to_string(width) + "_train_";
  const double flops = 3.0 * 2.0 * vae.forward_macs() * double(settings.batch);
  out[key + "samples_per_s"] = double(settings.batch) / t.best_s;
  out[key + "gflops"] = flops / t.best_s / 1e9;
  out[key + "median_s"] = t.median_s;
  out[key + "steps_timed"] = t.repetitions;
  out[key + "gflop_per_step"] = flops / 1e9;
  // Mean split of a timed step (the first call was the warm-up).
  std::array<double, 3> mean_phase{};
  for (size_t i = 1; i < phases.size(); ++i)
    for (int k = 0; k < 3; ++k) mean_phase[k] += phases[i][k] / double(phases.size() - 1);
  out[key + "forward_s"] = mean_phase[0];
  out[key + "backward_s"] = mean_phase[1];
  out[key + "optimizer_s"] = mean_phase[2];
  out["vae_ss_w" + std::to_string(width) + "_peak_rss_mib"] = peak_rss_mib();
  if (!reset) out["peak_rss_reset_failed"] = true;  // peaks then include earlier cases
}

const BenchCaseRegistrar gemm_case({"gemm", "1024x1024 float GEMM (Eigen), all threads", 0,
                                    bench_gemm});
const BenchCaseRegistrar vae64_case({"vae_ss_w64", "Simple Shapes VAE width 64 train step", 10,
                                     [](const BenchSettings& s, nlohmann::json& o) {
                                       bench_vae_train(64, s, o);
                                     }});
const BenchCaseRegistrar vae256_case({"vae_ss_w256", "Simple Shapes VAE width 256 train step",
                                      11, [](const BenchSettings& s, nlohmann::json& o) {
                                        bench_vae_train(256, s, o);
                                      }});
const BenchCaseRegistrar vae1024_case({"vae_ss_w1024",
                                       "Simple Shapes VAE width 1024 (paper) train step", 12,
                                       [](const BenchSettings& s, nlohmann::json& o) {
                                         bench_vae_train(1024, s, o);
                                       }});

std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> parts;
  std::stringstream ss(s);
  for (std::string part; std::getline(ss, part, ',');)
    if (!part.empty()) parts.push_back(part);
  return parts;
}

int run_bench_nn(const std::vector<std::string>& args) {
  ArgParser parser("gwrl bench nn", "Throughput of the nn library (GEMM, VAE training steps)");
  parser.flag("json", "print one JSON object (default: one key per line)")
      .option("only", "", "comma-separated case names to run (default: all; see --list)")
      .flag("list", "list the cases and exit")
      .option("threads", "0", "threads for Eigen and the nn kernels (0 = every core)")
      .option("batch", "128", "batch size of the training-step cases")
      .option("min-seconds", "5", "time each case for at least this long")
      .option("max-steps", "20", "at most this many timed repetitions per case");
  if (!parser.parse(args)) return 0;
  const auto cases = bench_cases();
  if (parser.get_flag("list")) {
    for (const auto& c : cases) std::printf("%-16s %s\n", c.name.c_str(), c.summary.c_str());
    return 0;
  }
  const auto only = split_commas(parser.get("only"));
  for (const auto& name : only)
    if (std::none_of(cases.begin(), cases.end(), [&](const BenchCase& c) { return c.name == name; }))
      throw UsageError("--only: unknown case '" + name + "' (see gwrl bench nn --list)");
  const int64_t threads = parser.get_int("threads"), batch = parser.get_int("batch");
  if (threads < 0) throw UsageError("--threads must be >= 0");
  if (batch < 2) throw UsageError("--batch must be >= 2 (batch norm needs two samples)");
  nn::set_num_threads(static_cast<int>(threads));
  BenchSettings settings;
  settings.threads = nn::num_threads();
  settings.batch = batch;
  settings.min_seconds = parser.get_double("min-seconds");
  settings.max_steps = static_cast<int>(std::max<int64_t>(1, parser.get_int("max-steps")));
  settings.min_steps = std::min(settings.min_steps, settings.max_steps);

  nlohmann::json out = nlohmann::json::object();
  out["impl"] = "gwrl";
  out["threads"] = settings.threads;
  out["batch"] = settings.batch;
  for (const auto& c : cases) {
    if (!only.empty() && std::find(only.begin(), only.end(), c.name) == only.end()) continue;
    if (!parser.get_flag("json")) std::fprintf(stderr, "running %s...\n", c.name.c_str());
    c.run(settings, out);
  }
  out["peak_rss_mib"] = peak_rss_mib();
  if (parser.get_flag("json")) {
    std::cout << out.dump(1) << "\n";
  } else {
    for (const auto& [key, value] : out.items()) std::cout << key << " " << value << "\n";
  }
  return 0;
}

const CommandRegistrar bench_nn_command({"bench nn", "benchmark the nn library (JSON with --json)",
                                         run_bench_nn});

}  // namespace
}  // namespace gwrl::cli
