// BatchedLayerNorm: K independent LayerNorms over the last dimension (a population of K
// networks), with a learned gain and bias per member (PyTorch's nn.LayerNorm, elementwise
// affine, eps 1e-5):
//
//   x [K, B, H] -> (x - mean) / sqrt(var + eps) * weight [K, 1, H] + bias [K, 1, H]
//
// network.layer_norm puts one after each hidden layer's Linear, before its ReLU (as PQN, Gallici
// et al. ICLR 2025, does). weight starts at 1 and bias at 0 for every member.
#pragma once

#include <cstdint>

#include <torch/arg.h>
#include <torch/nn/cloneable.h>
#include <torch/nn/pimpl.h>
#include <torch/types.h>

namespace chdqn {

struct BatchedLayerNormOptions {
  explicit BatchedLayerNormOptions(int64_t size) : size_(size) {}
  TORCH_ARG(int64_t, size);
  TORCH_ARG(int64_t, population) = 1;
  TORCH_ARG(double, eps) = 1e-5;
};

class BatchedLayerNormImpl : public torch::nn::Cloneable<BatchedLayerNormImpl> {
 public:
  explicit BatchedLayerNormImpl(BatchedLayerNormOptions options);
  void reset() override;
  torch::Tensor forward(const torch::Tensor& x);

  BatchedLayerNormOptions options;
  torch::Tensor weight;  // [K, 1, H]
  torch::Tensor bias;    // [K, 1, H]
};
TORCH_MODULE(BatchedLayerNorm);

}  // namespace chdqn
