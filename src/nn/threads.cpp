// Thread count shared by Eigen and the OpenMP loops in the nn kernels.
#include "nn/threads.h"

#include <Eigen/Core>
#include <algorithm>
#include <atomic>

namespace gwrl::nn {
namespace {
std::atomic<int> g_threads{0};  // 0 = not set: every core
}

void set_num_threads(int n) {
  const int use = n <= 0 ? omp_get_num_procs() : n;
  g_threads = use;
  omp_set_num_threads(use);
  Eigen::setNbThreads(use);
}

int num_threads() {
  const int n = g_threads.load();
  return n > 0 ? n : omp_get_num_procs();
}

}  // namespace gwrl::nn
