// Percentile bootstrap of the mean.
#include "rl/bootstrap.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace gwrl::rl {
namespace {

double quantile(const std::vector<double>& sorted, double q) {
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(sorted.size() - 1, lo + 1);
  return sorted[lo] + (pos - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

}  // namespace

ConfidenceInterval bootstrap_ci(const std::vector<double>& values, int resamples, double confidence,
                                Rng& rng) {
  if (values.empty()) throw std::invalid_argument("bootstrap_ci: no values");
  if (resamples < 1) throw std::invalid_argument("bootstrap_ci: resamples must be >= 1");
  if (!(confidence > 0 && confidence < 1))
    throw std::invalid_argument("bootstrap_ci: confidence must be in (0, 1)");
  const int64_t n = static_cast<int64_t>(values.size());
  ConfidenceInterval ci;
  ci.mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(n);
  std::vector<double> means(resamples);
  for (int r = 0; r < resamples; ++r) {
    double s = 0;
    for (int64_t i = 0; i < n; ++i) s += values[rng.randint(0, n - 1)];
    means[r] = s / static_cast<double>(n);
  }
  std::sort(means.begin(), means.end());
  ci.low = quantile(means, (1 - confidence) / 2);
  ci.high = quantile(means, (1 + confidence) / 2);
  return ci;
}

}  // namespace gwrl::rl
