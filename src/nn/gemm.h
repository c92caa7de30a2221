// The one matrix product every nn op uses: Eigen's single-threaded GEMM on a fixed
// partition of the output, the pieces spread over the nn threads. Eigen's own parallel
// GEMM picks its blocking (the depth of each partial sum) from the thread count, so its
// results change with it; here a piece's bounds depend only on the product's shape and
// each piece is one serial Eigen product, so the result is the same bits whatever
// nn::num_threads() says (nn/threads.cpp keeps Eigen itself serial).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>

#include "nn/threads.h"

namespace gwrl::nn {

// Pieces along the split dimension of an [m, n] x depth k product: at most 6 (even work
// for 1, 2, 3 or 6 threads), each at least 64 wide and 2^18 multiply-adds.
inline int64_t gemm_pieces(int64_t m, int64_t n, int64_t k) {
  const int64_t along = std::max(m, n);
  const int64_t by_work = m * n * k >> 18, by_width = along / 64;
  return std::clamp<int64_t>(std::min(by_work, by_width), 1, 6);
}

// dst = lhs * rhs (accumulate: dst += lhs * rhs). dst is an Eigen Map or Block (any
// storage order); lhs and rhs any Eigen matrix expressions with direct access (maps,
// their transposes and blocks).
template <class Dst, class Lhs, class Rhs>
void gemm(Dst&& dst, const Lhs& lhs, const Rhs& rhs, bool accumulate = false) {
  const int64_t m = dst.rows(), n = dst.cols(), k = lhs.cols();
  const int64_t pieces = gemm_pieces(m, n, k);
  const bool by_rows = m >= n;
  const int64_t along = by_rows ? m : n;
  auto run = [&](int64_t pb, int64_t pe) {
    for (int64_t p = pb; p < pe; ++p) {
      const int64_t lo = along * p / pieces, hi = along * (p + 1) / pieces;
      if (by_rows) {
        auto d = dst.middleRows(lo, hi - lo);
        if (accumulate)
          d.noalias() += lhs.middleRows(lo, hi - lo) * rhs;
        else
          d.noalias() = lhs.middleRows(lo, hi - lo) * rhs;
      } else {
        auto d = dst.middleCols(lo, hi - lo);
        if (accumulate)
          d.noalias() += lhs * rhs.middleCols(lo, hi - lo);
        else
          d.noalias() = lhs * rhs.middleCols(lo, hi - lo);
      }
    }
  };
  parallel_chunks(pieces, 1, run);
}

}  // namespace gwrl::nn
