// A record of the multiply-add ops (conv2d, conv_transpose2d, linear, matmul) that run on
// this thread while an OpTrace is alive: kind, shapes and multiply-add count. Benchmarks
// count a model's work from its own calls this way instead of restating its layer rule.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "nn/tensor.h"

namespace gwrl::nn {

struct OpRecord {
  std::string kind;  // "conv2d", "conv_transpose2d", "linear", "matmul"
  Shape x, w;        // input [N, C, H, W] or [N, in]; weight (matmul: the right operand)
  int stride = 1, padding = 0, output_padding = 0;
  int64_t macs = 0;  // multiply-adds of the forward
};

class OpTrace {
 public:
  OpTrace();
  ~OpTrace();
  OpTrace(const OpTrace&) = delete;
  OpTrace& operator=(const OpTrace&) = delete;

  const std::vector<OpRecord>& ops() const { return ops_; }
  int64_t macs() const;

 private:
  friend void record_op(OpRecord record);
  std::vector<OpRecord> ops_;
  OpTrace* outer_;
};

// Appends to the innermost live OpTrace of this thread; does nothing without one.
void record_op(OpRecord record);
bool op_trace_active();

}  // namespace gwrl::nn
