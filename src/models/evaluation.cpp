// Held-out metrics of the VAE, GW and AVAE (see evaluation.h for the list).
#include "models/evaluation.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "envs/env.h"
#include "envs/env_spec.h"
#include "models/gw_losses.h"
#include "models/image_batch.h"
#include "nn/losses.h"
#include "nn/ops.h"

namespace gwrl::models {

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// Absolute difference of two angles given as (cos, sin) pairs, in degrees within
// [0, period / 2]: the period is 2 pi for a heading, pi for an orientation that a half turn
// leaves unchanged (the Factory table).
double angle_error_deg(double c1, double s1, double c2, double s2, double period) {
  const double d = std::remainder(std::atan2(s1, c1) - std::atan2(s2, c2), period);
  return std::abs(d) * kRadToDeg;
}

double mean_sq_diff(const nn::Tensor& a, const nn::Tensor& b) {
  if (a.shape() != b.shape())
    throw std::invalid_argument("shapes " + a.shape_string() + " and " + b.shape_string() +
                                " differ");
  double s = 0;
  for (int64_t i = 0; i < a.numel(); ++i) {
    const double d = double(a[i]) - double(b[i]);
    s += d * d;
  }
  return a.numel() > 0 ? s / double(a.numel()) : 0.0;
}

}  // namespace

nlohmann::json metrics_json(const Metrics& m) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [k, v] : m) j[k] = v;
  return j;
}

double metric(const Metrics& m, const std::string& name) {
  for (const auto& [k, v] : m)
    if (k == name) return v;
  throw std::out_of_range("no metric " + name);
}

void add_attribute_errors(Metrics& out, const std::string& prefix, EnvKind kind,
                          const nn::Tensor& predicted, const nn::Tensor& target) {
  const AttrLayout layout = attr_layout(kind);
  if (predicted.shape() != target.shape() || predicted.rank() != 2 ||
      predicted.dim(1) != layout.dim())
    throw std::invalid_argument("add_attribute_errors: expected two [N, " +
                                std::to_string(layout.dim()) + "] tensors");
  const int64_t n = predicted.dim(0), d = layout.dim(), c0 = layout.classes;
  const std::string p = prefix + "/";
  if (layout.classes > 0) {
    const std::vector<int> pl = class_labels(predicted, layout), tl = class_labels(target, layout);
    int64_t correct = 0;
    for (int64_t i = 0; i < n; ++i) correct += pl[size_t(i)] == tl[size_t(i)];
    out.emplace_back(p + "class_accuracy", n ? double(correct) / double(n) : 0.0);
  }
  auto at = [&](const nn::Tensor& t, int64_t i, int64_t k) { return double(t[i * d + c0 + k]); };
  auto mean_over = [&](auto&& f) {
    double s = 0;
    for (int64_t i = 0; i < n; ++i) s += f(i);
    return n ? s / double(n) : 0.0;
  };
  auto abs_err = [&](int64_t k, double scale) {
    return mean_over(
        [&](int64_t i) { return std::abs(at(predicted, i, k) - at(target, i, k)) * scale; });
  };
  constexpr double kTurn = 2.0 * std::numbers::pi;
  auto angle_err = [&](int64_t kc, int64_t ks, double period) {
    return mean_over([&](int64_t i) {
      return angle_error_deg(at(predicted, i, kc), at(predicted, i, ks), at(target, i, kc),
                             at(target, i, ks), period);
    });
  };
  auto dist_err = [&](int64_t kx, int64_t ky, double scale) {
    return mean_over([&](int64_t i) {
      return std::hypot(at(predicted, i, kx) - at(target, i, kx),
                        at(predicted, i, ky) - at(target, i, ky)) *
             scale;
    });
  };
  using Kind = envs::AttrQuantity::Kind;
  for (const envs::AttrQuantity& q : envs::env_spec(kind).attr_quantities) {
    if (q.kind == Kind::kPoint) {
      out.emplace_back(p + q.name + "_pos_" + q.unit, dist_err(q.first, q.first + 1, q.scale));
    } else if (q.kind == Kind::kAngle) {
      out.emplace_back(p + q.name + "_" + q.unit,
                       angle_err(q.first, q.first + 1, q.period_turns * kTurn));
    } else if (!q.value_names.empty()) {
      for (int k = 0; k < q.count; ++k)
        out.emplace_back(p + q.value_names[size_t(k)] + "_" + q.unit,
                         abs_err(q.first + k, q.scale));
    } else {
      double sum = 0;
      for (int k = 0; k < q.count; ++k) sum += abs_err(q.first + k, q.scale);
      out.emplace_back(p + q.name + "_" + q.unit, sum / double(q.count));
    }
  }
  double mse = 0;
  for (int64_t i = 0; i < n; ++i)
    for (int64_t k = 0; k < layout.continuous; ++k) {
      const double e = at(predicted, i, k) - at(target, i, k);
      mse += e * e;
    }
  out.emplace_back(p + "mse", n ? mse / double(n * layout.continuous) : 0.0);
}

void add_alignment(Metrics& out, const std::string& prefix, const nn::Tensor& za,
                   const nn::Tensor& zb, int64_t batch) {
  if (za.shape() != zb.shape() || za.rank() != 2)
    throw std::invalid_argument("add_alignment: expected two [N, D] tensors");
  const int64_t n = za.dim(0), d = za.dim(1);
  auto normalised = [&](const nn::Tensor& z) {
    nn::Tensor u = z;
    for (int64_t i = 0; i < n; ++i) {
      double s = 0;
      for (int64_t k = 0; k < d; ++k) s += double(z[i * d + k]) * z[i * d + k];
      const float inv = float(1.0 / std::max(std::sqrt(s), 1e-12));
      for (int64_t k = 0; k < d; ++k) u[i * d + k] *= inv;
    }
    return u;
  };
  const nn::Tensor a = normalised(za), b = normalised(zb);
  auto cos = [&](int64_t i, int64_t j) {
    double s = 0;
    for (int64_t k = 0; k < d; ++k) s += double(a[i * d + k]) * b[j * d + k];
    return s;
  };
  double cos_sum = 0;
  for (int64_t i = 0; i < n; ++i) cos_sum += cos(i, i);
  out.emplace_back(prefix + "/cosine", n ? cos_sum / double(n) : 0.0);
  const int64_t full = n >= batch ? n / batch * batch : n;
  const int64_t bs = n >= batch ? batch : n;
  int64_t hits = 0, tries = 0;
  for (int64_t b0 = 0; b0 + bs <= full && bs > 0; b0 += bs)
    for (int64_t i = b0; i < b0 + bs; ++i) {
      int64_t best_ab = b0, best_ba = b0;
      for (int64_t j = b0; j < b0 + bs; ++j) {
        if (cos(i, j) > cos(i, best_ab)) best_ab = j;
        if (cos(j, i) > cos(best_ba, i)) best_ba = j;
      }
      hits += (best_ab == i) + (best_ba == i);
      tries += 2;
    }
  out.emplace_back(prefix + "/top1_retrieval", tries ? double(hits) / double(tries) : 0.0);
}

std::vector<int64_t> evaluation_items(const envs::Dataset& data, int64_t limit) {
  std::vector<int64_t> items(data.held_out().begin(), data.held_out().end());
  if (items.empty())
    throw std::invalid_argument("the dataset has no held-out split to evaluate on");
  if (int64_t(items.size()) > limit) items.resize(size_t(limit));
  return items;
}

std::vector<int64_t> visible_items(const envs::Dataset& data, std::span<const int64_t> items) {
  const auto env = envs::make_env(data.env_name());
  std::vector<int64_t> kept;
  for (int64_t i : items)
    if (env->object_visible({data.state(i), size_t(data.state_dim())})) kept.push_back(i);
  return kept;
}

Metrics evaluate_vae(const VaeModel& vae, const envs::Dataset& data,
                     std::span<const int64_t> items) {
  nn::NoGradGuard no_grad;
  double sq = 0, kl = 0;
  int64_t values = 0;
  constexpr size_t kChunk = 256;  // bounds memory for 128x128 images
  for (size_t b = 0; b < items.size(); b += kChunk) {
    const auto part = items.subspan(b, std::min(kChunk, items.size() - b));
    const nn::Tensor images = gather_images(data, part);
    EvalScope eval(vae.module());
    const Posterior q = vae.encode(nn::Var(images));
    sq += mean_sq_diff(vae.decode(q.mean.value()), images) * double(images.numel());
    values += images.numel();
    kl += nn::sum(nn::gaussian_kl_standard(q.mean, q.logvar)).item();
  }
  Metrics m;
  m.emplace_back("vae/recon_mse", values ? sq / double(values) : 0.0);
  m.emplace_back("vae/kl", items.empty() ? 0.0 : kl / double(items.size()));
  return m;
}

Metrics evaluate_gw(const GwModel& gw, const VaeModel& vae, const nn::Tensor& v_latents,
                    const envs::Dataset& data, std::span<const int64_t> items) {
  const EnvKind kind = env_kind(gw.config().env);
  const nn::Tensor v = gather_rows(v_latents, items), a = gather_attrs(data, items);
  const nn::Tensor images = gather_images(data, items);
  const Modality V = Modality::kV, A = Modality::kAttr;
  Metrics m;
  // Translation.
  add_attribute_errors(m, "tr_v_to_attr", kind, gw.translate(V, A, v), a);
  const nn::Tensor v_from_a = gw.translate(A, V, a);
  m.emplace_back("tr_attr_to_v/latent_mse", mean_sq_diff(v_from_a, v));
  m.emplace_back("tr_attr_to_v/image_mse", mean_sq_diff(vae.decode(v_from_a), images));
  m.emplace_back("vae_recon_image_mse", mean_sq_diff(vae.decode(v), images));
  // Demi-cycles and cycles.
  m.emplace_back("dcy_v/latent_mse", mean_sq_diff(gw.translate(V, V, v), v));
  add_attribute_errors(m, "dcy_attr", kind, gw.translate(A, A, a), a);
  m.emplace_back("cy_v/latent_mse", mean_sq_diff(gw.translate(A, V, gw.translate(V, A, v)), v));
  add_attribute_errors(m, "cy_attr", kind, gw.translate(V, A, v_from_a), a);
  // Alignment in the GW.
  add_alignment(m, "align", gw.encode(V, v), gw.encode(A, a));
  return m;
}

Metrics evaluate_avae(const AvaeModel& avae, const envs::Dataset& data,
                      std::span<const int64_t> items) {
  const EnvKind kind = env_kind(avae.config().env);
  const nn::Tensor images = gather_images(data, items), a = gather_attrs(data, items);
  const Modality V = Modality::kV, A = Modality::kAttr;
  const nn::Tensor zv = avae.encode_mean(V, images), za = avae.encode_mean(A, a);
  Metrics m;
  m.emplace_back("recon_v/image_mse", mean_sq_diff(avae.decode(V, zv), images));
  add_attribute_errors(m, "recon_attr", kind, avae.decode(A, za), a);
  add_attribute_errors(m, "tr_v_to_attr", kind, avae.decode(A, zv), a);
  m.emplace_back("tr_attr_to_v/image_mse", mean_sq_diff(avae.decode(V, za), images));
  add_alignment(m, "align", zv, za);
  return m;
}

}  // namespace gwrl::models
