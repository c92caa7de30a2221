// The metrics callback every trainer reports through; the run store records it, the
// terminal progress bar shows it.
#pragma once

#include <cstdint>
#include <functional>
#include <string_view>

namespace gwrl {

// (step, metric name, value), e.g. (1200, "loss/total", 0.031).
using MetricsSink = std::function<void(int64_t step, std::string_view name, double value)>;

}  // namespace gwrl
