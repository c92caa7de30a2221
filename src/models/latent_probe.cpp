// The linear probe of latent_probe.h: ridge regression solved on the normal equations in
// double (loops in a fixed order, Eigen's LDLT for the small d x d system), the penalty of
// each attribute group picked on a fixed validation split, then refitted on every training row.
// GCC 12 reports false -Wmaybe-uninitialized inside Eigen's AVX-512 GEMM kernels.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "models/latent_probe.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "envs/env.h"
#include "envs/env_spec.h"
#include "models/image_batch.h"

namespace gwrl::models {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kMinScale = 1e-12;  // a constant latent dimension keeps scale 1

// |angle(p) - angle(t)| of two (cos, sin) pairs, in degrees within [0, 180].
double circle_error_deg(const double* p, const double* t) {
  const double d = std::atan2(p[1], p[0]) - std::atan2(t[1], t[0]);
  return std::abs(std::remainder(d, 2.0 * std::numbers::pi)) * kRadToDeg;
}

// The inputs of a fit: standardised rows and the statistics used.
struct Standardised {
  VectorXd mean, scale;  // [d]
  RowMatrix xs;          // [n, d]
};

Standardised standardise(const MatrixXd& x) {
  const int64_t n = x.rows(), d = x.cols();
  Standardised s{VectorXd::Zero(d), VectorXd::Ones(d), RowMatrix(n, d)};
  for (int64_t j = 0; j < d; ++j) {
    double sum = 0;
    for (int64_t i = 0; i < n; ++i) sum += x(i, j);
    const double mean = n ? sum / double(n) : 0.0;
    double sq = 0;
    for (int64_t i = 0; i < n; ++i) sq += (x(i, j) - mean) * (x(i, j) - mean);
    const double sd = n ? std::sqrt(sq / double(n)) : 0.0;
    s.mean(j) = mean;
    s.scale(j) = sd > kMinScale ? sd : 1.0;
    for (int64_t i = 0; i < n; ++i) s.xs(i, j) = (x(i, j) - mean) / s.scale(j);
  }
  return s;
}

// xs^T xs ([d, d]) in a fixed order.
MatrixXd gram(const RowMatrix& xs) {
  const int64_t n = xs.rows(), d = xs.cols();
  MatrixXd g = MatrixXd::Zero(d, d);
  for (int64_t i = 0; i < n; ++i)
    for (int64_t a = 0; a < d; ++a) {
      const double xa = xs(i, a);
      for (int64_t b = a; b < d; ++b) g(a, b) += xa * xs(i, b);
    }
  for (int64_t a = 0; a < d; ++a)
    for (int64_t b = 0; b < a; ++b) g(a, b) = g(b, a);
  return g;
}

// A ridge problem on fixed rows: solved for several penalties from one Gram matrix.
class RidgeProblem {
 public:
  explicit RidgeProblem(const MatrixXd& x) : st_(standardise(x)), gram_(gram(st_.xs)) {}

  RidgeModel solve(const MatrixXd& y, double alpha) const {
    const int64_t n = st_.xs.rows(), d = st_.xs.cols(), k = y.cols();
    RidgeModel m{st_.mean, st_.scale, VectorXd::Zero(k), MatrixXd::Zero(d, k)};
    for (int64_t c = 0; c < k; ++c) {
      double sum = 0;
      for (int64_t i = 0; i < n; ++i) sum += y(i, c);
      m.y_mean(c) = n ? sum / double(n) : 0.0;
    }
    MatrixXd b = MatrixXd::Zero(d, k);  // xs^T (y - y_mean)
    for (int64_t i = 0; i < n; ++i)
      for (int64_t a = 0; a < d; ++a)
        for (int64_t c = 0; c < k; ++c) b(a, c) += st_.xs(i, a) * (y(i, c) - m.y_mean(c));
    MatrixXd g = gram_;
    g.diagonal().array() += alpha * double(std::max<int64_t>(n, 1));
    m.w = g.ldlt().solve(b);
    return m;
  }

 private:
  Standardised st_;
  MatrixXd gram_;
};

MatrixXd rows_of(const MatrixXd& m, const std::vector<int64_t>& rows) {
  MatrixXd out(int64_t(rows.size()), m.cols());
  for (size_t r = 0; r < rows.size(); ++r) out.row(int64_t(r)) = m.row(rows[r]);
  return out;
}

MatrixXd to_matrix(const nn::Tensor& t, const char* what) {
  if (t.rank() != 2)
    throw std::invalid_argument(std::string("linear_probe: ") + what + " must be [N, D]");
  MatrixXd m(t.dim(0), t.dim(1));
  for (int64_t i = 0; i < t.dim(0); ++i)
    for (int64_t j = 0; j < t.dim(1); ++j) m(i, j) = t[i * t.dim(1) + j];
  return m;
}

MatrixXd group_targets(const ProbeGroup& g, const nn::Tensor& attrs) {
  const int64_t n = attrs.dim(0), a = attrs.dim(1);
  RowMatrix y(n, g.width);
  for (int64_t i = 0; i < n; ++i) g.encode(attrs.data() + i * a, y.row(i).data());
  return y;
}

double mean_sq_error(const MatrixXd& p, const MatrixXd& t) {
  double s = 0;
  for (int64_t i = 0; i < p.rows(); ++i)
    for (int64_t c = 0; c < p.cols(); ++c) s += (p(i, c) - t(i, c)) * (p(i, c) - t(i, c));
  return p.size() ? s / double(p.size()) : 0.0;
}

// Mean over rows of g.score(predicted row, true row), one value per metric.
std::vector<double> mean_scores(const ProbeGroup& g, const MatrixXd& p, const MatrixXd& t) {
  std::vector<double> sum(g.metrics.size(), 0.0), item(g.metrics.size());
  std::vector<double> pr(size_t(g.width)), tr(size_t(g.width));
  for (int64_t i = 0; i < p.rows(); ++i) {
    for (int c = 0; c < g.width; ++c) pr[size_t(c)] = p(i, c), tr[size_t(c)] = t(i, c);
    g.score(pr.data(), tr.data(), item.data());
    for (size_t k = 0; k < sum.size(); ++k) sum[k] += item[k];
  }
  for (double& v : sum) v /= double(std::max<int64_t>(p.rows(), 1));
  return sum;
}

// The groups' builders: linear values scaled to a unit, a point with its distance, a
// circle angle, a mod-pi axis, a one-hot class block.
ProbeGroup linear_group(std::string name, int first, int count, double scale,
                        std::vector<std::string> metrics, bool mean_of_columns = false) {
  ProbeGroup g{std::move(name), count, nullptr, std::move(metrics), nullptr};
  g.encode = [first, count](const float* a, double* t) {
    for (int c = 0; c < count; ++c) t[c] = a[first + c];
  };
  g.score = [count, scale, mean_of_columns](const double* p, const double* t, double* out) {
    double sum = 0;
    for (int c = 0; c < count; ++c) {
      const double e = std::abs(p[c] - t[c]) * scale;
      if (!mean_of_columns) out[c] = e;
      sum += e;
    }
    if (mean_of_columns) out[0] = sum / double(count);
  };
  return g;
}

ProbeGroup point_group(std::string name, int first, double scale, const std::string& unit) {
  ProbeGroup g = linear_group(name, first, 2, scale,
                              {name + "_x_" + unit, name + "_y_" + unit, name + "_pos_" + unit});
  g.score = [scale](const double* p, const double* t, double* out) {
    out[0] = std::abs(p[0] - t[0]) * scale;
    out[1] = std::abs(p[1] - t[1]) * scale;
    out[2] = std::hypot(p[0] - t[0], p[1] - t[1]) * scale;
  };
  return g;
}

// Where a Factory attribute row keeps the robot's position and heading and the table's
// position (envs::EnvSpec::attr_quantities; no class block).
struct ViewColumns {
  int robot, heading, table;
};
ViewColumns view_columns(const envs::EnvSpec& spec) {
  return {spec.attr_quantity("robot").first, spec.attr_quantity("robot_heading").first,
          spec.attr_quantity("table").first};
}

// The table's position in the robot's frame, (ahead, left), from a Factory attribute row
// `a`, the offsets scaled by `scale`.
void table_in_view(const float* a, const ViewColumns& v, double scale, double* ahead_left) {
  const double dx = (double(a[v.table]) - a[v.robot]) * scale,
               dy = (double(a[v.table + 1]) - a[v.robot + 1]) * scale;
  const double c = a[v.heading], s = a[v.heading + 1];
  ahead_left[0] = c * dx + s * dy;
  ahead_left[1] = -s * dx + c * dy;
}

// The Factory table in the robot's frame (metres ahead, metres to the left), which is what
// the camera shows; the world position adds a rotation by the heading that no linear map
// of a view-based code can undo.
ProbeGroup table_view_group(const envs::EnvSpec& spec) {
  ProbeGroup g = point_group("table_view", 0, 1.0, "m");
  g.metrics = {"table_ahead_m", "table_left_m", "table_view_pos_m"};
  const ViewColumns v = view_columns(spec);
  const double scale = spec.attr_quantity("table").scale;
  g.encode = [v, scale](const float* a, double* t) { table_in_view(a, v, scale, t); };
  return g;
}

ProbeGroup circle_group(std::string name, int cos_column, std::string metric) {
  ProbeGroup g = linear_group(std::move(name), cos_column, 2, 1.0, {std::move(metric)});
  g.score = [](const double* p, const double* t, double* out) { out[0] = circle_error_deg(p, t); };
  return g;
}

// An orientation modulo pi given as (cos t, sin t): regressed as (cos 2t, sin 2t), which
// is continuous across t = 0 ~ pi; the error is half the doubled angle's, within [0, 90].
ProbeGroup axis_group(std::string name, int cos_column, std::string metric) {
  ProbeGroup g{std::move(name), 2, nullptr, {std::move(metric)}, nullptr};
  g.encode = [cos_column](const float* a, double* t) {
    const double c = a[cos_column], s = a[cos_column + 1];
    t[0] = c * c - s * s;
    t[1] = 2.0 * c * s;
  };
  g.score = [](const double* p, const double* t, double* out) {
    out[0] = 0.5 * circle_error_deg(p, t);
  };
  return g;
}

ProbeGroup class_group(int classes) {
  ProbeGroup g = linear_group("class", 0, classes, 1.0, {"class_accuracy"});
  g.score = [classes](const double* p, const double* t, double* out) {
    const int pc = int(std::max_element(p, p + classes) - p);
    const int tc = int(std::max_element(t, t + classes) - t);
    out[0] = pc == tc ? 1.0 : 0.0;
  };
  return g;
}

}  // namespace

MatrixXd RidgeModel::predict(const MatrixXd& x) const {
  const int64_t n = x.rows(), d = w.rows(), k = w.cols();
  if (x.cols() != d) throw std::invalid_argument("RidgeModel::predict: wrong input width");
  MatrixXd out(n, k);
  for (int64_t i = 0; i < n; ++i)
    for (int64_t c = 0; c < k; ++c) {
      double s = y_mean(c);
      for (int64_t a = 0; a < d; ++a) s += (x(i, a) - x_mean(a)) / x_scale(a) * w(a, c);
      out(i, c) = s;
    }
  return out;
}

RidgeModel fit_ridge(const MatrixXd& x, const MatrixXd& y, double alpha) {
  if (x.rows() != y.rows()) throw std::invalid_argument("fit_ridge: x and y rows differ");
  return RidgeProblem(x).solve(y, alpha);
}

std::vector<double> ridge_alphas() {
  std::vector<double> a;
  for (int e = -6; e <= 2; ++e) a.push_back(std::pow(10.0, e));
  return a;
}

std::vector<ProbeGroup> probe_groups(EnvKind kind) {
  using Kind = envs::AttrQuantity::Kind;
  const envs::EnvSpec& spec = envs::env_spec(kind);
  const int c = spec.attr_classes;
  std::vector<ProbeGroup> groups;
  if (c > 0) groups.push_back(class_group(c));
  for (const envs::AttrQuantity& q : spec.attr_quantities) {
    const int first = c + q.first;
    if (q.kind == Kind::kPoint) {
      groups.push_back(point_group(q.name, first, q.scale, q.unit));
    } else if (q.kind == Kind::kAngle) {
      const std::string metric = q.name + "_" + q.unit;
      groups.push_back(q.period_turns == 1 ? circle_group(q.name, first, metric)
                                           : axis_group(q.name, first, metric));
    } else if (!q.value_names.empty()) {
      std::vector<std::string> metrics;
      for (const auto& v : q.value_names) metrics.push_back(v + "_" + q.unit);
      groups.push_back(linear_group(q.name, first, q.count, q.scale, std::move(metrics)));
    } else {
      groups.push_back(
          linear_group(q.name, first, q.count, q.scale, {q.name + "_" + q.unit}, true));
    }
    // The Factory camera sees the table relative to the robot: probed after its position.
    if (kind == EnvKind::kFactory && q.name == "table") groups.push_back(table_view_group(spec));
  }
  return groups;
}

Metrics linear_probe(EnvKind kind, const nn::Tensor& train_z, const nn::Tensor& train_attrs,
                     const nn::Tensor& test_z, const nn::Tensor& test_attrs,
                     const ProbeOptions& options) {
  const MatrixXd ztr = to_matrix(train_z, "train_z"), zte = to_matrix(test_z, "test_z");
  const int attr_dim = attr_layout(kind).dim();
  if (train_attrs.rank() != 2 || test_attrs.rank() != 2 || train_attrs.dim(1) != attr_dim ||
      test_attrs.dim(1) != attr_dim || train_attrs.dim(0) != ztr.rows() ||
      test_attrs.dim(0) != zte.rows() || zte.cols() != ztr.cols())
    throw std::invalid_argument("linear_probe: expected latents [N, d] and attributes [N, " +
                                std::to_string(attr_dim) + "] of matching rows");
  const int every = options.validation_every;
  if (every < 2) throw std::invalid_argument("linear_probe: validation_every must be >= 2");
  if (ztr.rows() < 2 * every)
    throw std::invalid_argument("linear_probe: " + std::to_string(ztr.rows()) +
                                " training rows are too few");
  std::vector<int64_t> fit_rows, val_rows;
  for (int64_t i = 0; i < ztr.rows(); ++i)
    (i % every == every - 1 ? val_rows : fit_rows).push_back(i);
  const RidgeProblem fit_problem(rows_of(ztr, fit_rows)), full_problem(ztr);
  const MatrixXd zval = rows_of(ztr, val_rows);

  Metrics m, alphas;
  for (const ProbeGroup& g : probe_groups(kind)) {
    const MatrixXd ytr = group_targets(g, train_attrs), yte = group_targets(g, test_attrs);
    const MatrixXd yfit = rows_of(ytr, fit_rows), yval = rows_of(ytr, val_rows);
    double best_alpha = 0, best = std::numeric_limits<double>::infinity();
    for (double a : ridge_alphas()) {
      const double e = mean_sq_error(fit_problem.solve(yfit, a).predict(zval), yval);
      if (e < best) best = e, best_alpha = a;
    }
    alphas.emplace_back("probe_alpha/" + g.name, best_alpha);
    if (zte.rows() == 0) continue;
    const RidgeModel model = full_problem.solve(ytr, best_alpha);
    const MatrixXd constant = model.y_mean.transpose().replicate(zte.rows(), 1);
    const std::vector<double> probe = mean_scores(g, model.predict(zte), yte);
    const std::vector<double> base = mean_scores(g, constant, yte);
    for (size_t k = 0; k < g.metrics.size(); ++k) {
      m.emplace_back("probe/" + g.metrics[k], probe[k]);
      m.emplace_back("probe_constant/" + g.metrics[k], base[k]);
    }
  }
  m.insert(m.end(), alphas.begin(), alphas.end());
  m.emplace_back("probe_items/train", double(ztr.rows()));
  m.emplace_back("probe_items/test", double(zte.rows()));
  return m;
}

nn::Tensor view_factors(EnvKind kind, const nn::Tensor& attrs) {
  const int attr_dim = attr_layout(kind).dim();
  if (attrs.rank() != 2 || attrs.dim(1) != attr_dim)
    throw std::invalid_argument("view_factors: expected attributes [N, " +
                                std::to_string(attr_dim) + "]");
  if (kind != EnvKind::kFactory) return attrs;
  const envs::EnvSpec& spec = envs::env_spec(kind);
  const ViewColumns vc = view_columns(spec);
  const int rot = spec.attr_quantity("table_rotation").first, hue = spec.attr_quantity("hue").first;
  constexpr int kFactors = 10;
  const int64_t n = attrs.dim(0);
  nn::Tensor out({n, kFactors});  // [N, 10]
  for (int64_t i = 0; i < n; ++i) {
    const float* a = attrs.data() + i * attr_dim;
    float* f = out.data() + i * kFactors;
    const double c = a[vc.heading], s = a[vc.heading + 1];
    double view[2];  // the table ahead and to the left, in normalised units
    table_in_view(a, vc, 1.0, view);
    // The table's rotation t relative to the heading h: cos(t - h), sin(t - h), doubled
    // since the table is symmetric under a half turn.
    const double rc = a[rot] * c + a[rot + 1] * s, rs = a[rot + 1] * c - a[rot] * s;
    const double v[kFactors] = {a[vc.robot], a[vc.robot + 1],   c,           s,      view[0],
                                view[1],     rc * rc - rs * rs, 2 * rc * rs, a[hue], a[hue + 1]};
    for (int k = 0; k < kFactors; ++k) f[k] = float(v[k]);
  }
  return out;
}

namespace {

nn::Tensor encode_items(const VaeModel& vae, const envs::Dataset& data,
                        const std::vector<int64_t>& items) {
  constexpr size_t kChunk = 256;  // bounds memory for 128x128 images
  const int64_t d = vae.latent_dim();
  nn::Tensor out({int64_t(items.size()), d});
  for (size_t b = 0; b < items.size(); b += kChunk) {
    const std::span<const int64_t> part(items.data() + b, std::min(kChunk, items.size() - b));
    const nn::Tensor mean = vae.encode_mean(gather_images(data, part), int64_t(kChunk));
    std::copy(mean.data(), mean.data() + mean.numel(), out.data() + int64_t(b) * d);
  }
  return out;
}

}  // namespace

Metrics probe_vae(const VaeModel& vae, const envs::Dataset& data,
                  std::span<const int64_t> test_items, const nn::Tensor* latents) {
  if (env_kind(data.env_name()) != vae.env())
    throw std::invalid_argument("probe_vae: the dataset is for " + data.env_name() +
                                ", the VAE for " + env_name(vae.env()));
  if (latents && (latents->rank() != 2 || latents->dim(0) != data.size() ||
                  latents->dim(1) != vae.latent_dim()))
    throw std::invalid_argument("probe_vae: latents must be [dataset size, latent]");
  const auto u_v = data.u_v();
  const std::vector<int64_t> train =
      visible_items(data, u_v.first(std::min<size_t>(u_v.size(), size_t(kProbeTrainItems))));
  const std::vector<int64_t> test = visible_items(data, test_items);
  if (int64_t(train.size()) < 2 * ProbeOptions{}.validation_every)  // too few to fit: no scores
    return {{"probe_items/train", double(train.size())}, {"probe_items/test", double(test.size())}};
  auto z = [&](const std::vector<int64_t>& items) {
    return latents ? gather_rows(*latents, items) : encode_items(vae, data, items);
  };
  const nn::Tensor train_attrs = gather_attrs(data, train), test_attrs = gather_attrs(data, test);
  Metrics m = linear_probe(vae.env(), z(train), train_attrs, z(test), test_attrs);
  for (const auto& [name, value] :
       linear_probe(vae.env(), view_factors(vae.env(), train_attrs), train_attrs,
                    view_factors(vae.env(), test_attrs), test_attrs))
    if (name.rfind("probe/", 0) == 0) m.emplace_back("probe_reference/" + name.substr(6), value);
  m.emplace_back("probe_items/test_not_visible", double(test_items.size() - test.size()));
  return m;
}

}  // namespace gwrl::models
