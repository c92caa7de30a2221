// Batch normalisation (Ioffe & Szegedy 2015) with torch.nn.functional.batch_norm semantics,
// one pass per statistic, parallel over channels (each channel's sums on one thread, in
// the fixed order of nn/simd.h).
#include <cmath>
#include <stdexcept>

#include "nn/ops.h"
#include "nn/simd.h"
#include "nn/threads.h"

namespace gwrl::nn {

Var batch_norm(const Var& x, const Var& gamma, const Var& beta, Tensor& running_mean,
               Tensor& running_var, bool training, float momentum, float eps) {
  if (x.rank() != 2 && x.rank() != 4)
    throw std::invalid_argument("batch_norm: expects [N, C] or [N, C, H, W], got " +
                                x.shape_string());
  const int64_t N = x.dim(0), C = x.dim(1), P = x.rank() == 4 ? x.dim(2) * x.dim(3) : 1, M = N * P;
  const Shape cshape{C};
  if (gamma.defined() && gamma.shape() != cshape)
    throw_shape_error("batch_norm", x.shape(), gamma.shape(), "(input, gamma) differ in channels");
  if (beta.defined() && beta.shape() != cshape)
    throw_shape_error("batch_norm", x.shape(), beta.shape(), "(input, beta) differ in channels");
  if (running_mean.shape() != cshape)
    throw_shape_error("batch_norm", x.shape(), running_mean.shape(),
                      "(input, running_mean) differ in channels");
  if (running_var.shape() != cshape)
    throw_shape_error("batch_norm", x.shape(), running_var.shape(),
                      "(input, running_var) differ in channels");
  if (training && M < 2)
    throw std::invalid_argument("batch_norm: training needs more than one value per channel, got " +
                                x.shape_string());

  Tensor mean(cshape), invstd(cshape);
  const float* px = x.value().data();
  if (training) {
    parallel_chunks(C, 1, [&](int64_t cb, int64_t ce) {
      for (int64_t c = cb; c < ce; ++c) {
        double s = 0.0;
        for (int64_t n = 0; n < N; ++n) {
          s += simd::sum(px + (n * C + c) * P, P);
        }
        const double m = s / static_cast<double>(M);
        double ss = 0.0;
        for (int64_t n = 0; n < N; ++n) {
          ss += simd::sum_sq_dev(px + (n * C + c) * P, P, static_cast<float>(m));
        }
        const double var = ss / static_cast<double>(M);
        mean[c] = static_cast<float>(m);
        invstd[c] = static_cast<float>(1.0 / std::sqrt(var + eps));
        running_mean[c] = (1.0f - momentum) * running_mean[c] + momentum * static_cast<float>(m);
        running_var[c] = (1.0f - momentum) * running_var[c] +
                         momentum * static_cast<float>(ss / static_cast<double>(M - 1));
      }
    });
  } else {
    for (int64_t c = 0; c < C; ++c) {
      mean[c] = running_mean[c];
      invstd[c] = 1.0f / std::sqrt(running_var[c] + eps);
    }
  }

  Tensor y = Tensor::uninitialized(x.shape());
  float* py = y.data();
  const float* pg = gamma.defined() ? gamma.value().data() : nullptr;
  const float* pb = beta.defined() ? beta.value().data() : nullptr;
  parallel_chunks(N * C, std::max<int64_t>(1, 16384 / P), [&](int64_t qb, int64_t qe) {
    for (int64_t q = qb; q < qe; ++q) {
      const int64_t c = q % C;
      const float scale = invstd[c] * (pg ? pg[c] : 1.0f);
      const float shift = (pb ? pb[c] : 0.0f) - mean[c] * scale;
      const float* src = px + q * P;
      float* dst = py + q * P;
      for (int64_t i = 0; i < P; ++i) dst[i] = src[i] * scale + shift;
    }
  });

  return make_op_result(
      std::move(y), {x, gamma, beta},
      [N, C, P, M, training, mean = std::move(mean), invstd = std::move(invstd)](Node& self) {
        const float* g = self.grad.data();
        const float* px = self.parent_value(0).data();
        const bool has_gamma = !self.parent_value(1).empty();
        const float* pg = has_gamma ? self.parent_value(1).data() : nullptr;
        // Per channel: sum(dy) and sum(dy * xhat).
        Tensor sum_dy(Shape{C}), sum_dy_xhat(Shape{C});
        parallel_chunks(C, 1, [&](int64_t cb, int64_t ce) {
          for (int64_t c = cb; c < ce; ++c) {
            double s1 = 0.0, s2 = 0.0;
            for (int64_t n = 0; n < N; ++n) {
              const float* gp = g + (n * C + c) * P;
              s1 += simd::sum(gp, P);
              s2 += simd::sum_prod_dev(gp, px + (n * C + c) * P, P, mean[c]);
            }
            sum_dy[c] = static_cast<float>(s1);
            sum_dy_xhat[c] = static_cast<float>(s2) * invstd[c];
          }
        });
        if (self.needs_grad(1)) self.parent_grad(1).add_(sum_dy_xhat);
        if (self.needs_grad(2)) self.parent_grad(2).add_(sum_dy);
        if (!self.needs_grad(0)) return;
        float* gx = self.parent_grad(0).data();
        const float inv_m = 1.0f / static_cast<float>(M);
        parallel_chunks(N * C, std::max<int64_t>(1, 16384 / P), [&](int64_t qb, int64_t qe) {
          for (int64_t q = qb; q < qe; ++q) {
            const int64_t c = q % C;
            const float k = invstd[c] * (pg ? pg[c] : 1.0f);
            const float* gp = g + q * P;
            float* dst = gx + q * P;
            if (!training) {
              for (int64_t i = 0; i < P; ++i) dst[i] += gp[i] * k;
              continue;
            }
            // dx = k * (dy - mean(dy) - xhat * mean(dy * xhat))
            const float* xp = px + q * P;
            const float m1 = sum_dy[c] * inv_m, m2 = sum_dy_xhat[c] * inv_m, is = invstd[c],
                        mu = mean[c];
            for (int64_t i = 0; i < P; ++i) dst[i] += k * (gp[i] - m1 - (xp[i] - mu) * is * m2);
          }
        });
      });
}

}  // namespace gwrl::nn
