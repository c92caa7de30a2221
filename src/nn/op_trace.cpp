// Thread-local stack of live OpTraces (op_trace.h).
#include "nn/op_trace.h"

namespace gwrl::nn {
namespace {
thread_local OpTrace* t_active = nullptr;
}

OpTrace::OpTrace() : outer_(t_active) { t_active = this; }
OpTrace::~OpTrace() { t_active = outer_; }

int64_t OpTrace::macs() const {
  int64_t total = 0;
  for (const auto& op : ops_) total += op.macs;
  return total;
}

void record_op(OpRecord record) {
  if (t_active) t_active->ops_.push_back(std::move(record));
}

bool op_trace_active() { return t_active != nullptr; }

}  // namespace gwrl::nn
