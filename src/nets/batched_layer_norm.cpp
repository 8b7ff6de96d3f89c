#include "nets/batched_layer_norm.h"

#include <torch/torch.h>

namespace chdqn {

BatchedLayerNormImpl::BatchedLayerNormImpl(BatchedLayerNormOptions options_)
    : options(std::move(options_)) {
  reset();
}

void BatchedLayerNormImpl::reset() {
  weight = register_parameter("weight", torch::ones({options.population(), 1, options.size()}));
  bias = register_parameter("bias", torch::zeros({options.population(), 1, options.size()}));
}

torch::Tensor BatchedLayerNormImpl::forward(const torch::Tensor& x) {
  const torch::Tensor mean = x.mean(-1, true);
  const torch::Tensor centred = x - mean;
  const torch::Tensor var = centred.square().mean(-1, true);  // biased, as nn.LayerNorm
  return centred * torch::rsqrt(var + options.eps()) * weight + bias;
}

}  // namespace chdqn
