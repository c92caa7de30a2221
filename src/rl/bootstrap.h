// Percentile-bootstrap confidence interval of a mean, as the paper reports over the 5
// policy seeds (95%, 10 000 resamples by default).
#pragma once

#include <vector>

#include "util/rng.h"

namespace gwrl::rl {

struct ConfidenceInterval {
  double mean = 0, low = 0, high = 0;
};

// Resamples `values` with replacement `resamples` times and takes the (1-confidence)/2
// and (1+confidence)/2 quantiles (linear interpolation) of the resampled means. One value
// gives a zero-width interval; an empty list throws std::invalid_argument.
ConfidenceInterval bootstrap_ci(const std::vector<double>& values, int resamples, double confidence,
                                Rng& rng);

}  // namespace gwrl::rl
