// Thread control for the nn kernels (OpenMP). Default: every core. The setting belongs to
// the calling thread. Every kernel splits its work into pieces fixed by the problem's
// shape, never by the thread count, and sums in a fixed order, so the count changes speed
// only, never a bit of a result.
#pragma once

#include <atomic>
#include <cstdint>

namespace gwrl::nn {

void set_num_threads(int n);  // a fixed count for the calling thread (<= 0: every core)
// The calling thread's count from now on is `*shared` (at least 1), read at each kernel,
// so its owner may change it while the thread computes; nullptr goes back to the fixed
// count. `*shared` must outlive its use (follow_num_threads(nullptr) or set_num_threads).
void follow_num_threads(const std::atomic<int>* shared);
int num_threads();

// Splits [0, n) into one contiguous chunk per thread and calls f(begin, end) on each; runs
// inline when n is below `grain` per thread or when already inside a parallel region.
// The chunk bounds depend on the thread count: f must give every index the same result
// whichever chunk holds it (no sums across indices).
template <class F>
void parallel_chunks(int64_t n, int64_t grain, F&& f);

}  // namespace gwrl::nn

#include <omp.h>

namespace gwrl::nn {

template <class F>
void parallel_chunks(int64_t n, int64_t grain, F&& f) {
  const int threads = num_threads();
  if (threads <= 1 || n < 2 * grain || omp_in_parallel()) {
    if (n > 0) f(int64_t{0}, n);
    return;
  }
  const int64_t max_chunks = n / grain;
  const int use = static_cast<int>(max_chunks < threads ? max_chunks : threads);
#pragma omp parallel num_threads(use)
  {
    const int64_t t = omp_get_thread_num();
    const int64_t count = omp_get_num_threads();
    const int64_t begin = n * t / count, end = n * (t + 1) / count;
    if (end > begin) f(begin, end);
  }
}

}  // namespace gwrl::nn
