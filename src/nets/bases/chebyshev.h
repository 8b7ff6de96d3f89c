// chebyshev: the paper's Phi(s) (Yazdannik et al., Section 3.2): T_0..T_N of each normalised
// state dimension, [T0(z1)..TN(z1), T0(z2)..TN(z2), ...], D (N + 1) features.
//
//   T0 = 1, T1 = z, T_{n+1} = 2 z T_n - T_{n-1}
//
// evaluated with torch ops so autograd differentiates it. No learnable parameters (the paper's
// CartPole parameter counts imply none): the Linear layer after it learns the coefficients.
#pragma once

#include <torch/nn/cloneable.h>
#include <torch/nn/pimpl.h>

#include "nets/feature_layer.h"

namespace chdqn {

class ChebyshevLayerImpl : public torch::nn::Cloneable<ChebyshevLayerImpl>, public FeatureLayer {
 public:
  explicit ChebyshevLayerImpl(FeatureLayerArgs args);
  void reset() override;
  // [..., D] with values in [-1, 1] -> [..., D * (N + 1)].
  torch::Tensor forward(const torch::Tensor& z) override;
  bool has_fast_features() const override { return true; }
  void fast_features(int64_t k, const float* z, float* out) const override;

  FeatureLayerArgs args;
};
TORCH_MODULE(ChebyshevLayer);

// T0..TN of one value into t[0, N] in float, as forward() computes them: (2 z) T_{n-1} -
// T_{n-2}, two roundings, no fused multiply-add. (chebyshev_kan uses it too.)
void chebyshev_values(float z, int64_t degree, float* t);
// The same with torch ops: [..., D] -> [..., D, N + 1].
torch::Tensor chebyshev_stack(const torch::Tensor& z, int64_t degree);

const BasisSpec& chebyshev_basis();

}  // namespace chdqn
