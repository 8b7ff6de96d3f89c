// fourier: cos(n pi (z + 1) / 2), n = 0..N, per normalised state dimension - the Chebyshev basis
// without the arccos warp (T_n(z) = cos(n arccos z)): the control that isolates what is
// specific to Chebyshev (Konidaris et al. 2011's uncoupled Fourier basis). D (N + 1) features,
// in ChebyshevLayer's layout.
#pragma once

#include <vector>

#include <torch/nn/cloneable.h>
#include <torch/nn/pimpl.h>

#include "nets/feature_layer.h"

namespace chdqn {

class FourierLayerImpl : public torch::nn::Cloneable<FourierLayerImpl>, public FeatureLayer {
 public:
  explicit FourierLayerImpl(FeatureLayerArgs args);
  void reset() override;
  // [..., D] with values in [-1, 1] -> [..., D * (N + 1)].
  torch::Tensor forward(const torch::Tensor& z) override;
  bool has_fast_features() const override { return true; }
  void fast_features(int64_t k, const float* z, float* out) const override;

  FeatureLayerArgs args;
  torch::Tensor frequencies;  // buffer [N + 1]: n * pi / 2

 private:
  std::vector<float> frequencies_;  // the same, for fast_features
};
TORCH_MODULE(FourierLayer);

// [N + 1]: float(n) * float(pi / 2), as torch::arange(N + 1, kFloat32) * (pi / 2) computes it.
std::vector<float> fourier_frequencies(int64_t degree);

const BasisSpec& fourier_basis();

}  // namespace chdqn
