// chebyshev_kan: a Kolmogorov-Arnold layer with learnable Chebyshev coefficients on every
// input-output edge (SynodicMonth's ChebyKAN), in place of the MLP's first Linear layer:
//
//   h_j = sum_i sum_n c_{i,j,n} T_n(tanh(z_i)),    c ~ N(0, (1 / (D (N + 1)))^2)  (ChebyKAN's init)
//
// for j < the first hidden width, followed by the activation as the Linear was. Written as
// ChebyKAN does (tanh squash, no bias), so the comparison is with the published layer. Note
// what this is: a bias-free linear layer on the Chebyshev features of tanh(z) - Ch-DQN's first
// Linear already learns a coefficient per edge and polynomial; this layer differs from cheb<N>
// in the squash, the missing bias and the initialisation (docs/networks.md).
#pragma once

#include <torch/nn/cloneable.h>
#include <torch/nn/pimpl.h>

#include "nets/feature_layer.h"

namespace chdqn {

class ChebyshevKanLayerImpl : public torch::nn::Cloneable<ChebyshevKanLayerImpl>,
                              public FeatureLayer {
 public:
  explicit ChebyshevKanLayerImpl(FeatureLayerArgs args);
  void reset() override;
  // z [K, B, D] -> [K, B, H]: T_0..T_N of tanh(z), contracted with each member's coefficients.
  torch::Tensor forward(const torch::Tensor& z) override;
  void initialize(std::span<Rng> rngs) override;

  FeatureLayerArgs args;
  torch::Tensor coefficients;  // parameter [K, D (N + 1), H]: c_{i,j,n} at row i (N + 1) + n
};
TORCH_MODULE(ChebyshevKanLayer);

const BasisSpec& chebyshev_kan_basis();

}  // namespace chdqn
