// Direct convolution kernels for few channels on large grids (the Factory encoder's first
// layers, the decoders' last layers and RGB convs): no patch matrix, vectorised over output
// pixels, one image at a time so its data stays in cache. A stride-s convolution is first
// rewritten as a stride-1 correlation over s*s phase planes of the zero-padded input (the
// polyphase form), so every inner loop reads consecutive floats. Internal to
// conv_kernels.cpp, which picks this path or the patch-matrix GEMM per layer.
#pragma once

#include <cstdint>

#include "nn/conv_geom.h"

namespace gwrl::nn::conv_detail {

// Whether the direct kernels serve this geometry with O output channels (kernel small
// enough for their unrolled loops) and are expected to beat the patch matrix + GEMM.
bool direct_conv_supported(const ConvGeom& g);
bool direct_conv_preferred(const ConvGeom& g, int64_t O);

// x [N, g.c, g.h, g.w], w [O, g.c, kh, kw] -> y [N, O, g.ho, g.wo] (overwritten, or added to).
void direct_conv_forward(const float* x, const float* w, const ConvGeom& g, int64_t N, int64_t O,
                         float* y, bool accumulate = false);
// gx [N, g.c, g.h, g.w] += the input gradient given gy [N, O, g.ho, g.wo].
void direct_conv_backward_input(const float* gy, const float* w, const ConvGeom& g, int64_t N,
                                int64_t O, float* gx);
// gw [O, g.c, kh, kw] += the weight gradient. The batch is summed in fixed pieces, then the
// pieces in order, so the bits do not depend on the thread count.
void direct_conv_backward_weight(const float* x, const float* gy, const ConvGeom& g, int64_t N,
                                 int64_t O, float* gw);

}  // namespace gwrl::nn::conv_detail
