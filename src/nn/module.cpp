// Recursive parameter / buffer collection and training-mode propagation.
#include "nn/module.h"

namespace gwrl::nn {

void Module::collect(ParamList& params, BufferList& buffers, const std::string& prefix) {
  ParamList own_p;
  BufferList own_b;
  own_parameters(own_p, own_b);
  for (auto& [name, p] : own_p) params.emplace_back(prefix + name, p);
  for (auto& [name, b] : own_b) buffers.emplace_back(prefix + name, b);
  ChildList kids;
  children(kids);
  for (auto& [name, child] : kids) child->collect(params, buffers, prefix + name + ".");
}

std::vector<Var> Module::parameters() {
  std::vector<Var> out;
  for (auto& [name, p] : named_parameters()) out.push_back(*p);
  return out;
}

ParamList Module::named_parameters() {
  ParamList p;
  BufferList b;
  collect(p, b);
  return p;
}

BufferList Module::named_buffers() {
  ParamList p;
  BufferList b;
  collect(p, b);
  return b;
}

int64_t Module::parameter_count() {
  int64_t n = 0;
  for (auto& [name, p] : named_parameters()) n += p->numel();
  return n;
}

void Module::set_training(bool on) {
  training_ = on;
  ChildList kids;
  children(kids);
  for (auto& [name, child] : kids) child->set_training(on);
}

void Module::zero_grad() {
  for (auto& [name, p] : named_parameters()) p->zero_grad();
}

}  // namespace gwrl::nn
