// monomial: the powers z^0..z^N of each normalised state dimension (D (N + 1) features) - the
// worked example of docs/extending.md, "Adding a basis".
#pragma once

#include <torch/nn/cloneable.h>
#include <torch/nn/pimpl.h>

#include "nets/feature_layer.h"

namespace chdqn {

class MonomialLayerImpl : public torch::nn::Cloneable<MonomialLayerImpl>, public FeatureLayer {
 public:
  explicit MonomialLayerImpl(FeatureLayerArgs args) : args(std::move(args)) { reset(); }
  void reset() override {}
  // [..., D] in [-1, 1] -> [..., D (N + 1)]: z^0(z1)..z^N(z1), z^0(z2), ...
  torch::Tensor forward(const torch::Tensor& z) override;
  // Optional: the same numbers as plain loops, for the fast implementation's per-step path.
  bool has_fast_features() const override { return true; }
  void fast_features(int64_t k, const float* z, float* out) const override;

  FeatureLayerArgs args;
};
TORCH_MODULE(MonomialLayer);

const BasisSpec& monomial_basis();

}  // namespace chdqn
