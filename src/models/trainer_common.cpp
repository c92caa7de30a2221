// The shared training loop: progress, window-mean metrics, NaN check, checkpoints.
#include "models/trainer_common.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "util/progress.h"
#include "util/rng.h"

namespace gwrl::models {

void check_finite(const std::string& model, const std::string& loss, int64_t step, double value) {
  if (std::isfinite(value)) return;
  throw TrainingDiverged(model + " training diverged: loss '" + loss + "' is " +
                         (std::isnan(value) ? "NaN" : "infinite") + " at step " +
                         std::to_string(step) + " (try a lower learning rate)");
}

BatchSampler::BatchSampler(std::vector<int64_t> pool, int64_t batch_size, uint64_t seed)
    : pool_(std::move(pool)), batch_size_(batch_size), seed_(seed) {
  if (pool_.empty()) throw std::invalid_argument("BatchSampler: empty index set");
  if (batch_size_ <= 0) throw std::invalid_argument("BatchSampler: batch size must be > 0");
}

const std::vector<int64_t>& BatchSampler::permutation(int64_t epoch) {
  if (epoch != cached_epoch_) {
    cached_ = Rng(mix_seed(seed_, uint64_t(epoch))).permutation(int64_t(pool_.size()));
    cached_epoch_ = epoch;
  }
  return cached_;
}

std::vector<int64_t> BatchSampler::batch(int64_t step) {
  const int64_t n = int64_t(pool_.size());
  std::vector<int64_t> out;
  out.reserve(size_t(batch_size_));
  for (int64_t k = 0; k < batch_size_; ++k) {
    const int64_t p = step * batch_size_ + k;
    out.push_back(pool_[size_t(permutation(p / n)[size_t(p % n)])]);
  }
  return out;
}

std::string checkpoint_file(const std::string& dir) { return dir + "/checkpoint.gwck"; }

namespace {

std::string format_loss(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

}  // namespace

int64_t run_train_loop(const TrainLoop& loop, const TrainOptions& options) {
  int64_t step = 0;
  const std::string ckpt =
      options.checkpoint_dir.empty() ? "" : checkpoint_file(options.checkpoint_dir);
  if (!ckpt.empty()) std::filesystem::create_directories(options.checkpoint_dir);
  if (options.resume && !ckpt.empty() && std::filesystem::exists(ckpt)) step = loop.load(ckpt);
  const int64_t end =
      options.stop_after >= 0 ? std::min(options.stop_after, loop.total_steps) : loop.total_steps;
  ProgressBar bar(loop.model, loop.total_steps, options.progress);
  bar.update(step);
  std::vector<std::pair<std::string, double>> window;
  int64_t window_steps = 0;
  auto flush_metrics = [&](int64_t at) {
    if (window_steps == 0) return;
    if (options.metrics)
      for (const auto& [name, sum] : window)
        options.metrics(at, loop.model + "/" + name, sum / double(window_steps));
    window.clear();
    window_steps = 0;
  };
  // The metrics sink may throw to stop the run (a cancelled stage): a checkpoint of the
  // step reached is written first, so the resumed run loses no step.
  auto report = [&](int64_t at) {
    try {
      flush_metrics(at);
    } catch (...) {
      if (!ckpt.empty()) {
        try {
          loop.save(ckpt, step);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "%s: no checkpoint at the stop: %s\n", loop.model.c_str(), e.what());
        }
      }
      throw;
    }
  };
  std::string status;
  while (step < end) {
    const StepLosses losses = loop.step(step);
    for (const auto& [name, v] : losses) check_finite(loop.model, name, step, v);
    if (window.empty())
      window.assign(losses.begin(), losses.end());
    else
      for (size_t i = 0; i < losses.size() && i < window.size(); ++i)
        window[i].second += losses[i].second;
    ++window_steps;
    ++step;
    if (!losses.empty()) status = losses[0].first + " " + format_loss(losses[0].second);
    if (step % std::max<int64_t>(1, options.log_every) == 0) report(step);
    if (!ckpt.empty() && options.checkpoint_every > 0 && step % options.checkpoint_every == 0 &&
        step < end)
      loop.save(ckpt, step);
    bar.update(step, status);
  }
  report(step);
  if (!ckpt.empty()) loop.save(ckpt, step);
  bar.finish(status);
  return step;
}

}  // namespace gwrl::models
