// A held-out linear probe of a latent code: ridge regression from the latent (the VAE's
// posterior mean) to each attribute group of the environment, fitted on training items and
// scored on held-out items where the described object is visible, beside the score of a
// constant prediction (the training mean). Follows the usual linear-probe protocol
// (standardised inputs, unpenalised intercept, penalty chosen on a validation split).
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "envs/dataset.h"
#include "models/evaluation.h"
#include "models/model_config.h"
#include "models/vae.h"
#include "nn/tensor.h"

namespace gwrl::models {

// y ~ ((x - x_mean) / x_scale) w + y_mean.
struct RidgeModel {
  Eigen::VectorXd x_mean, x_scale, y_mean;                  // [d], [d], [k]
  Eigen::MatrixXd w;                                        // [d, k]
  Eigen::MatrixXd predict(const Eigen::MatrixXd& x) const;  // [n, d] -> [n, k]
};
// Minimises |y - f(x)|^2 + alpha * n * |w|^2 over the n rows of x ([n, d]) and y ([n, k]).
// Sums run in a fixed order in double, so the fit does not depend on the thread count.
RidgeModel fit_ridge(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y, double alpha);
// The penalties tried, per row of standardised input: 1e-6 .. 1e2, decades.
std::vector<double> ridge_alphas();

// One attribute group the probe regresses jointly (e.g. the table position, x and y).
struct ProbeGroup {
  std::string name;
  int width = 0;  // regression targets
  // attribute vector -> the group's regression targets ([width]).
  std::function<void(const float* attr, double* target)> encode;
  std::vector<std::string> metrics;  // reported per item, averaged over the test items
  // Per-item values (one per metric) of predicted targets against true ones.
  std::function<void(const double* predicted, const double* truth, double* out)> score;
};
// Simple Shapes: class (one-vs-rest, accuracy), x, y, size (px), rotation (deg), colour
// (0-255). Factory: robot x, y, distance (m), heading (deg), table x, y, distance (m),
// the table in the robot's frame (ahead, left, distance, m), rotation (deg, mod 180: the
// table is symmetric), hue (deg on the hue circle). Angles are
// regressed as (cos, sin) and read back with atan2; the table rotation as (cos 2t, sin 2t).
std::vector<ProbeGroup> probe_groups(EnvKind kind);

struct ProbeOptions {
  int validation_every = 5;  // every 5th training row validates the penalty, then all refit
};

// The probe on explicit rows: z [n, d] latents, attrs [n, attr_dim]. Metrics (in report
// order): probe/<metric>, probe_constant/<metric>, probe_alpha/<group>, probe_items/train,
// probe_items/test.
Metrics linear_probe(EnvKind kind, const nn::Tensor& train_z, const nn::Tensor& train_attrs,
                     const nn::Tensor& test_z, const nn::Tensor& test_attrs,
                     const ProbeOptions& options = {});

// The ideal code the probe is measured against: the scene's factors as the camera shows
// them, one column each (Factory: robot x, y, cos and sin of its heading, the table ahead
// and to the left of the robot, the table's rotation relative to the heading as cos 2t and
// sin 2t, the hue as cos and sin; Simple Shapes: the attribute vector itself), from
// attributes [n, attr_dim] -> [n, k]. A linear probe of it bounds what a linear probe of
// any view-based latent can reach: e.g. the table's world position needs the products of
// heading and view offset that no linear map forms (docs/models.md, "What the latent holds").
nn::Tensor view_factors(EnvKind kind, const nn::Tensor& attrs);

// At most this many training items (the first ones) fit the probe.
inline constexpr int64_t kProbeTrainItems = 20000;

// The probe of a VAE on a dataset: fitted on the first kProbeTrainItems training items,
// scored on `test_items`, both kept only where Env::object_visible holds. `latents`
// ([data.size(), latent], as cached_latents gives them) saves encoding; null encodes the
// items' posterior means here. With fewer than 2 * validation_every training items it
// reports only the item counts. Adds probe_reference/<metric>: the same probe of
// view_factors on the same items.
Metrics probe_vae(const VaeModel& vae, const envs::Dataset& data,
                  std::span<const int64_t> test_items, const nn::Tensor* latents = nullptr);

}  // namespace gwrl::models
