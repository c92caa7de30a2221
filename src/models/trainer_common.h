// What every representation-model trainer shares: options (seed, progress bar, metrics
// sink, checkpoints, resume), deterministic stateless batch sampling (so a resumed run
// draws exactly the batches the uninterrupted one would), the training loop with its
// progress bar, metrics and checkpoint cadence, and the NaN/Inf check that stops a run.
#pragma once

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "util/metrics.h"

namespace gwrl::models {

struct TrainOptions {
  uint64_t seed = 0;
  bool progress = true;             // terminal progress bar with loss and ETA (stderr)
  MetricsSink metrics;              // may be empty; gets (step, "loss/...", value)
  std::string checkpoint_dir;       // empty: no checkpoints
  int64_t checkpoint_every = 1000;  // steps between checkpoints (one is always written at the end)
  bool resume = false;              // continue from checkpoint_dir's checkpoint if there is one
  int64_t log_every = 50;           // steps between metrics reports (window means)
  int64_t stop_after = -1;          // >= 0: stop after this many steps as if interrupted (tests)
};

// A loss that became NaN or infinite: the run stops with this instead of training on garbage.
struct TrainingDiverged : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Throws TrainingDiverged naming the model, loss and step if `value` is not finite.
void check_finite(const std::string& model, const std::string& loss, int64_t step, double value);

// Batches drawn without replacement epoch by epoch from `pool` (indices into a dataset);
// epoch e uses a permutation seeded by (seed, e), so batch(step) depends only on the step.
class BatchSampler {
 public:
  BatchSampler(std::vector<int64_t> pool, int64_t batch_size, uint64_t seed);
  std::vector<int64_t> batch(int64_t step);

 private:
  const std::vector<int64_t>& permutation(int64_t epoch);

  std::vector<int64_t> pool_;
  int64_t batch_size_;
  uint64_t seed_;
  int64_t cached_epoch_ = -1;
  std::vector<int64_t> cached_;
};

// Named losses of one step; the first entry is the total that was optimised.
using StepLosses = std::vector<std::pair<std::string, double>>;

struct TrainLoop {
  std::string model;  // "vae", "gw", "avae": progress label, error messages, metric prefix
  int64_t total_steps = 0;
  // Runs optimisation step `step` (0-based) and returns its losses.
  std::function<StepLosses(int64_t step)> step;
  // Writes a checkpoint (model, optimiser) to `path`, to resume at `next_step`.
  std::function<void(const std::string& path, int64_t next_step)> save;
  // Reads a checkpoint and returns the step to resume at.
  std::function<int64_t(const std::string& path)> load;
};

// The checkpoint file inside a checkpoint directory.
std::string checkpoint_file(const std::string& dir);

// Runs the loop from step 0 (or the checkpoint's step when resuming) to total_steps (or
// options.stop_after); reports "<model>/<loss>" window means to the metrics sink every
// log_every steps. Returns the number of the next step (total_steps when complete).
int64_t run_train_loop(const TrainLoop& loop, const TrainOptions& options);

}  // namespace gwrl::models
