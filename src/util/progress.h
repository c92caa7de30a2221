// A terminal progress bar with rate, ETA and a short status (e.g. the current loss).
// Writes to stderr, redraws at most ten times a second, and prints plain lines when
// stderr is not a terminal (CI logs).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace gwrl {

class ProgressBar {
 public:
  ProgressBar(std::string label, int64_t total, bool enabled = true);
  ~ProgressBar();
  // Sets the absolute position and an optional status text.
  void update(int64_t done, const std::string& status = "");
  void finish(const std::string& status = "");
  // The time left, when the caller knows better than the count's rate (stages of very
  // different sizes); `at_least`: a floor, shown as ">". Negative: back to the rate.
  void set_eta(double seconds, bool at_least = false);

 private:
  void draw(bool final_line);

  std::string label_;
  int64_t total_;
  int64_t done_ = 0;
  bool enabled_;
  bool tty_;
  bool finished_ = false;
  std::string status_;
  double eta_ = -1;
  bool eta_at_least_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

// "1h02m", "3m05s", "12s"
std::string format_duration(double seconds);

}  // namespace gwrl
