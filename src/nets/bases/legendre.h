// legendre: the Legendre polynomials P_0..P_N of each normalised state dimension - a polynomial
// basis of the same shape and count as chebyshev (D (N + 1) features), orthogonal under the
// uniform weight instead of Chebyshev's 1 / sqrt(1 - z^2): the control for "Chebyshev or any
// polynomial".
//
//   P0 = 1, P1 = z, P_{n+1} = ((2n + 1) z P_n - n P_{n-1}) / (n + 1)     (Bonnet's recursion)
#pragma once

#include <torch/nn/cloneable.h>
#include <torch/nn/pimpl.h>

#include "nets/feature_layer.h"

namespace chdqn {

class LegendreLayerImpl : public torch::nn::Cloneable<LegendreLayerImpl>, public FeatureLayer {
 public:
  explicit LegendreLayerImpl(FeatureLayerArgs args);
  void reset() override;
  // [..., D] in [-1, 1] -> [..., D (N + 1)], P_0(z1)..P_N(z1), P_0(z2)...
  torch::Tensor forward(const torch::Tensor& z) override;
  bool has_fast_features() const override { return true; }
  void fast_features(int64_t k, const float* z, float* out) const override;

  FeatureLayerArgs args;
};
TORCH_MODULE(LegendreLayer);

const BasisSpec& legendre_basis();

}  // namespace chdqn
