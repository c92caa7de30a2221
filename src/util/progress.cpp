#include "util/progress.h"

#include <unistd.h>

#include <cstdio>

namespace gwrl {

std::string format_duration(double seconds) {
  if (seconds < 0 || seconds != seconds) return "?";
  const long s = long(seconds + 0.5);
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", s / 3600, (s % 3600) / 60);
  else if (s >= 60)
    std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%lds", s);
  return buf;
}

ProgressBar::ProgressBar(std::string label, int64_t total, bool enabled)
    : label_(std::move(label)),
      total_(total > 0 ? total : 1),
      enabled_(enabled),
      tty_(isatty(STDERR_FILENO)),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_ - std::chrono::seconds(100)) {}

ProgressBar::~ProgressBar() {
  if (!finished_) finish();
}

void ProgressBar::update(int64_t done, const std::string& status) {
  done_ = done;
  if (!status.empty()) status_ = status;
  const auto now = std::chrono::steady_clock::now();
  // Non-terminal output gets a line every 10 s, a terminal a redraw every 100 ms.
  const auto interval = tty_ ? std::chrono::milliseconds(100) : std::chrono::milliseconds(10000);
  if (now - last_draw_ < interval) return;
  last_draw_ = now;
  draw(false);
}

void ProgressBar::finish(const std::string& status) {
  if (finished_) return;
  finished_ = true;
  done_ = total_;
  if (!status.empty()) status_ = status;
  draw(true);
}

void ProgressBar::set_eta(double seconds, bool at_least) {
  eta_ = seconds;
  eta_at_least_ = at_least;
}

void ProgressBar::draw(bool final_line) {
  if (!enabled_) return;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double frac = double(done_) / double(total_);
  const double rate = elapsed > 0 ? double(done_) / elapsed : 0.0;
  const double eta = eta_ >= 0 ? eta_ : rate > 0 ? double(total_ - done_) / rate : -1.0;
  const std::string eta_text =
      (eta_ >= 0 && eta_at_least_ ? "eta >" : "eta ") + format_duration(eta);
  constexpr int kWidth = 24;
  const int filled = int(frac * kWidth);
  std::string bar(size_t(filled), '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "%s%s [%s] %3d%% %lld/%lld %.0f/s %s %s%s", tty_ ? "\r\033[K" : "",
               label_.c_str(), bar.c_str(), int(frac * 100), (long long)done_, (long long)total_,
               rate, final_line ? format_duration(elapsed).c_str() : eta_text.c_str(),
               status_.c_str(), (final_line || !tty_) ? "\n" : "");
  std::fflush(stderr);
}

}  // namespace gwrl
