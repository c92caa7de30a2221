// Reverse-mode automatic differentiation on a dynamic tape (define-by-run, like PyTorch
// autograd): every op on Vars that need gradients records a Node holding its parents and a
// backward closure; backward() runs the closures in reverse topological order.
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "nn/tensor.h"

namespace gwrl::nn {

struct Node;
// Reads self.grad and accumulates into the parents' grads (only those that require grad).
using BackwardFn = std::function<void(Node& self)>;

struct Node {
  Tensor value;
  Tensor grad;  // empty until something flows into it
  bool requires_grad = false;
  std::vector<std::shared_ptr<Node>> parents;
  BackwardFn backward;

  bool is_leaf() const { return !backward; }
  // The grad, allocated as zeros shaped like value on first use.
  Tensor& grad_buffer();
  // Helpers for backward closures.
  bool needs_grad(size_t i) const { return parents[i]->requires_grad; }
  const Tensor& parent_value(size_t i) const { return parents[i]->value; }
  Tensor& parent_grad(size_t i) { return parents[i]->grad_buffer(); }
};

// A cheap handle to a graph node; copies share the node.
class Var {
 public:
  // The empty Var (e.g. "no bias").
  Var() = default;
  explicit Var(Tensor value, bool requires_grad = false);

  bool defined() const { return node_ != nullptr; }
  const Tensor& value() const;
  // In-place access for optimisers and initialisers; does not touch the tape.
  Tensor& mutable_value();
  // The accumulated gradient; an empty Tensor if none has flowed in yet.
  const Tensor& grad() const;
  Tensor& mutable_grad();
  bool has_grad() const { return defined() && !node_->grad.empty(); }

  const Shape& shape() const { return value().shape(); }
  int64_t dim(int i) const { return value().dim(i); }
  int rank() const { return value().rank(); }
  int64_t numel() const { return value().numel(); }
  float item() const { return value().item(); }
  std::string shape_string() const { return value().shape_string(); }

  bool requires_grad() const { return defined() && node_->requires_grad; }
  void set_requires_grad(bool on);

  // Backpropagates from this one-element Var, seeding d(this)/d(this) = 1. Leaf grads
  // accumulate (call zero_grad between steps); intermediate grads are freed once used.
  void backward() const;
  // Backpropagates with an explicit seed gradient shaped like this Var.
  void backward(const Tensor& seed) const;

  // A new leaf sharing no history (value copied).
  Var detach() const;
  // Zeroes the gradient in place (keeps the allocation).
  void zero_grad();

  Node* node() const { return node_.get(); }
  const std::shared_ptr<Node>& node_ptr() const { return node_; }

 private:
  std::shared_ptr<Node> node_;
};

// While alive, ops on this thread record no graph (rollouts, evaluation).
struct NoGradGuard {
  NoGradGuard();
  ~NoGradGuard();
  NoGradGuard(const NoGradGuard&) = delete;
  NoGradGuard& operator=(const NoGradGuard&) = delete;

 private:
  bool previous_;
};

bool grad_enabled();

// Builds an op's output: records parents and backward only if grad mode is on and some
// input requires grad.
Var make_op_result(Tensor value, std::vector<Var> inputs, BackwardFn backward);

}  // namespace gwrl::nn
