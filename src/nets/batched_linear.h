// BatchedLinear: K independent linear layers applied in one op (a population of K networks).
//
//   x [K, B, in]  ->  baddbmm(bias [K, 1, out], x, weight [K, in, out])  ->  [K, B, out]
//
// With K = 1 it is an ordinary torch::nn::Linear (same initialisation: LibTorch's default,
// U(-1/sqrt(in), 1/sqrt(in)) for weight and bias). Member k's slice never mixes with another's,
// so a member computes the same numbers whatever population it is in.
#pragma once

#include <cstdint>
#include <span>

#include <torch/arg.h>
#include <torch/nn/cloneable.h>
#include <torch/nn/pimpl.h>
#include <torch/types.h>

namespace chdqn {

struct BatchedLinearOptions {
  BatchedLinearOptions(int64_t in, int64_t out) : in_(in), out_(out) {}
  TORCH_ARG(int64_t, in);
  TORCH_ARG(int64_t, out);
  TORCH_ARG(int64_t, population) = 1;  // K
};

class BatchedLinearImpl : public torch::nn::Cloneable<BatchedLinearImpl> {
 public:
  explicit BatchedLinearImpl(BatchedLinearOptions options);
  void reset() override;
  // Re-draws member k's weights from `generators[k]` (LibTorch's default Linear init).
  void initialize(std::span<torch::Generator> generators);
  // [K, B, in] -> [K, B, out].
  torch::Tensor forward(const torch::Tensor& x);

  BatchedLinearOptions options;
  torch::Tensor weight;  // [K, in, out]
  torch::Tensor bias;    // [K, 1, out]
};
TORCH_MODULE(BatchedLinear);

}  // namespace chdqn
