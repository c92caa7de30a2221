// Tape bookkeeping: node creation, topological backward, no-grad mode.
#include "nn/autodiff.h"

#include <stdexcept>
#include <unordered_set>

namespace gwrl::nn {
namespace {
thread_local bool t_grad_enabled = true;
const Tensor kEmptyTensor;
}  // namespace

Tensor& Node::grad_buffer() {
  if (grad.empty() && !value.empty()) grad = Tensor(value.shape(), 0.0f);
  return grad;
}

Var::Var(Tensor value, bool requires_grad) : node_(std::make_shared<Node>()) {
  node_->value = std::move(value);
  node_->requires_grad = requires_grad;
}

const Tensor& Var::value() const {
  if (!node_) throw std::logic_error("Var::value: empty Var");
  return node_->value;
}

Tensor& Var::mutable_value() {
  if (!node_) throw std::logic_error("Var::mutable_value: empty Var");
  return node_->value;
}

const Tensor& Var::grad() const { return node_ ? node_->grad : kEmptyTensor; }

Tensor& Var::mutable_grad() {
  if (!node_) throw std::logic_error("Var::mutable_grad: empty Var");
  return node_->grad_buffer();
}

void Var::set_requires_grad(bool on) {
  if (!node_) throw std::logic_error("Var::set_requires_grad: empty Var");
  node_->requires_grad = on;
}

void Var::backward() const {
  if (!node_) throw std::logic_error("Var::backward: empty Var");
  if (node_->value.numel() != 1) {
    throw std::invalid_argument("Var::backward: root must have one element, has shape " +
                                shape_string() + " (pass a seed gradient)");
  }
  backward(Tensor(node_->value.shape(), 1.0f));
}

void Var::backward(const Tensor& seed) const {
  if (!node_) throw std::logic_error("Var::backward: empty Var");
  if (!node_->requires_grad) {
    throw std::logic_error(
        "Var::backward: the root does not require grad (no parameter reaches it, or built under "
        "NoGradGuard)");
  }
  if (seed.shape() != node_->value.shape())
    throw_shape_error("Var::backward", seed.shape(), node_->value.shape(), "(seed, root) differ");

  // Iterative post-order DFS: children (parents in the graph) before a node, so the reverse
  // is a valid order in which every node has received all its gradient before it runs.
  std::vector<Node*> order;
  std::unordered_set<Node*> visited;
  std::vector<std::pair<Node*, size_t>> stack;
  stack.emplace_back(node_.get(), 0);
  visited.insert(node_.get());
  while (!stack.empty()) {
    auto& [node, next] = stack.back();
    if (next < node->parents.size()) {
      Node* p = node->parents[next++].get();
      if (p->requires_grad && visited.insert(p).second) stack.emplace_back(p, 0);
    } else {
      order.push_back(node);
      stack.pop_back();
    }
  }
  node_->grad_buffer().add_(seed);
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    Node* node = *it;
    if (node->is_leaf()) continue;
    if (!node->grad.empty()) node->backward(*node);
    node->grad = Tensor();  // intermediate grads are not kept (like PyTorch non-leaves)
  }
}

Var Var::detach() const { return Var(value(), false); }

void Var::zero_grad() {
  if (node_ && !node_->grad.empty()) node_->grad.set_zero();
}

NoGradGuard::NoGradGuard() : previous_(t_grad_enabled) { t_grad_enabled = false; }
NoGradGuard::~NoGradGuard() { t_grad_enabled = previous_; }

bool grad_enabled() { return t_grad_enabled; }

Var make_op_result(Tensor value, std::vector<Var> inputs, BackwardFn backward) {
  Var out(std::move(value), false);
  if (!t_grad_enabled) return out;
  bool any = false;
  for (const Var& v : inputs) any = any || v.requires_grad();
  if (!any) return out;
  Node* n = out.node();
  n->requires_grad = true;
  n->parents.reserve(inputs.size());
  for (Var& v : inputs) {
    // Undefined inputs (absent bias) become a no-grad placeholder so indices stay stable.
    n->parents.push_back(v.defined() ? v.node_ptr() : std::make_shared<Node>());
  }
  n->backward = std::move(backward);
  return out;
}

}  // namespace gwrl::nn
