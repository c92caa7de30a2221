// Thread count of the nn kernels, per calling thread: two stages running in one process
// each keep their own, either a fixed count or a shared one the job runner changes while
// the stage runs. Eigen itself never threads: its parallel GEMM picks blocking sizes from
// the thread count (so results would follow it); nn/gemm.h splits products instead.
#include "nn/threads.h"

#include <Eigen/Core>
#include <algorithm>

namespace gwrl::nn {
namespace {
thread_local int t_threads = 0;                           // 0 = not set: every core
thread_local const std::atomic<int>* t_shared = nullptr;  // set: read at every kernel
// Eigen's setting is process-wide; set before main so no product ever runs threaded.
const bool g_eigen_serial = (Eigen::setNbThreads(1), true);
}  // namespace

void set_num_threads(int n) {
  t_shared = nullptr;
  t_threads = n <= 0 ? omp_get_num_procs() : n;
  omp_set_num_threads(t_threads);
  Eigen::setNbThreads(1);
}

void follow_num_threads(const std::atomic<int>* shared) {
  t_shared = shared;
  Eigen::setNbThreads(1);
}

int num_threads() {
  (void)g_eigen_serial;
  if (t_shared) return std::max(1, t_shared->load(std::memory_order_relaxed));
  return t_threads > 0 ? t_threads : omp_get_num_procs();
}

}  // namespace gwrl::nn
