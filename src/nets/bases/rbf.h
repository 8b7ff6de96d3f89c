// rbf: Gaussian bumps on N + 1 evenly spaced centres per normalised state dimension,
//
//   phi_{i,j} = exp(-(z_i - c_j)^2 / (2 sigma^2)),   c_j = -1 + 2 j / N,   sigma = width * 2 / N
//
// D (N + 1) features in chebyshev's layout: a local basis (each feature sees one region of a
// dimension) against the global polynomials. network.rbf.width is sigma in units of the centres'
// spacing (default 1). N >= 1.
#pragma once

#include <torch/nn/cloneable.h>
#include <torch/nn/pimpl.h>

#include "nets/feature_layer.h"

namespace chdqn {

class RbfLayerImpl : public torch::nn::Cloneable<RbfLayerImpl>, public FeatureLayer {
 public:
  explicit RbfLayerImpl(FeatureLayerArgs args);
  void reset() override;
  // [..., D] in [-1, 1] -> [..., D (N + 1)].
  torch::Tensor forward(const torch::Tensor& z) override;

  FeatureLayerArgs args;
  torch::Tensor centres;  // buffer [N + 1]
  double sigma = 1.0;
};
TORCH_MODULE(RbfLayer);

const BasisSpec& rbf_basis();

}  // namespace chdqn
