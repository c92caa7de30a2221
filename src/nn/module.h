// Module: the base of every trainable model. A module lists its own parameters, buffers and
// children on demand (no stored pointers), so modules stay copyable and movable; names are
// dotted paths ("enc.0.weight") as in PyTorch state dicts, used by checkpoints.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "nn/autodiff.h"

namespace gwrl::nn {

using ParamList = std::vector<std::pair<std::string, Var*>>;
using BufferList = std::vector<std::pair<std::string, Tensor*>>;

class Module;
using ChildList = std::vector<std::pair<std::string, Module*>>;

class Module {
 public:
  virtual ~Module() = default;

  // Own parameters and buffers (leaf layers override).
  virtual void own_parameters(ParamList& params, BufferList& buffers) {
    (void)params;
    (void)buffers;
  }
  // Named child modules (composite modules override).
  virtual void children(ChildList& out) { (void)out; }

  // Everything below `prefix`, recursively: own entries, then each child under "name.".
  void collect(ParamList& params, BufferList& buffers, const std::string& prefix = "");
  std::vector<Var> parameters();
  ParamList named_parameters();
  BufferList named_buffers();
  int64_t parameter_count();

  // Recursively sets training mode (batch norm uses batch statistics when training).
  void set_training(bool on);
  bool training() const { return training_; }
  void zero_grad();

 private:
  bool training_ = true;
};

}  // namespace gwrl::nn
