// SVG line charts of the failing-sensor evaluations (rl/sensor.h): per environment and
// algorithm, one panel per (data regime, training modality) and graded setting (flicker p,
// noise s, switch k...), the normalised return against the level, one line per
// representation with its 95% bootstrap band over seeds.
#pragma once

#include <string>
#include <vector>

#include "experiment/results.h"

namespace gwrl::experiment {

// Empty when the experiment has no failing-sensor rows for that environment and algorithm.
std::string robustness_svg(const std::vector<Aggregate>& aggs, const std::string& env,
                           const std::string& algorithm);

// Writes robustness_<env>_<algorithm>.svg for every pair with failing-sensor rows into `dir`;
// returns the paths.
std::vector<std::string> write_robustness_figures(const std::vector<Aggregate>& aggs,
                                                  const std::string& dir);

}  // namespace gwrl::experiment
