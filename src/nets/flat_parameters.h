// FlatParameters: a module's parameters moved into one contiguous [K, P] buffer (K population
// members, P parameters per member), each parameter becoming a view of it, and (optionally)
// their gradients views of one [K, P] gradient buffer.
//
// Why: an optimizer step, a target-network copy, a gradient clip or a checkpoint of member k is
// then one op on one tensor instead of one per parameter tensor (LibTorch's per-op overhead
// dominates at these sizes; docs/performance.md). Autograd accumulates into the gradient views
// in place, so `zero_grad()` is one `zero_()`.
#pragma once

#include <cstdint>
#include <vector>

#include <torch/nn/module.h>
#include <torch/types.h>

namespace chdqn {

class FlatParameters {
 public:
  // Every parameter of `module` must have leading dimension `population`.
  FlatParameters(torch::nn::Module& module, int64_t population, bool with_grad);

  torch::Tensor& data() { return data_; }  // [K, P]
  torch::Tensor& grad() { return grad_; }  // [K, P] (undefined unless with_grad)
  const torch::Tensor& data() const { return data_; }
  int64_t population() const { return data_.size(0); }
  int64_t per_member() const { return data_.size(1); }
  void zero_grad() { grad_.zero_(); }
  void zero_grad(int64_t k);  // member k's row only (plain memory, no tensor op)

 private:
  torch::Tensor data_;
  torch::Tensor grad_;
};

}  // namespace chdqn
