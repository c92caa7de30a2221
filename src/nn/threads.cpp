// Thread count of the nn kernels, per calling thread: two stages running in one process
// each keep their own. Eigen itself never threads: its parallel GEMM picks blocking sizes
// from the thread count (so results would follow it); nn/gemm.h splits products instead.
#include "nn/threads.h"

#include <Eigen/Core>

namespace gwrl::nn {
namespace {
thread_local int t_threads = 0;  // 0 = not set: every core
// Eigen's setting is process-wide; set before main so no product ever runs threaded.
const bool g_eigen_serial = (Eigen::setNbThreads(1), true);
}  // namespace

void set_num_threads(int n) {
  t_threads = n <= 0 ? omp_get_num_procs() : n;
  omp_set_num_threads(t_threads);
  Eigen::setNbThreads(1);
}

int num_threads() {
  (void)g_eigen_serial;
  return t_threads > 0 ? t_threads : omp_get_num_procs();
}

}  // namespace gwrl::nn
