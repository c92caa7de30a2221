// SVG bar charts laid out like the paper's Figure 3: per environment and algorithm, one
// panel per data regime, each split into unimodal | multimodal | cross-modal bars of the
// normalised return (random policy = 0) with 95% bootstrap intervals.
#pragma once

#include <string>
#include <vector>

#include "experiment/results.h"

namespace gwrl::experiment {

// The figure for one environment and algorithm (regime "all" rows, the unimodal ones,
// appear in every regime panel).
std::string figure_svg(const std::vector<Aggregate>& aggs, const std::string& env,
                       const std::string& algorithm);

// Writes fig3_<env>_<algorithm>.svg for every pair present into `dir`; returns the paths.
// Failing-sensor rows are left out (experiment/robustness_figure.h draws them).
std::vector<std::string> write_figures(const std::vector<Aggregate>& aggs, const std::string& dir);

}  // namespace gwrl::experiment
