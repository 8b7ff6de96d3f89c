// fourier_coupled: Konidaris et al. (2011)'s full Fourier basis, cos(pi c . u) for every
// coefficient vector c in {0..N}^D, u = (z + 1) / 2 - products of dimensions (cosines of sums
// of frequencies). (N + 1)^D features limit it to few dimensions or low N: at most 4,096
// (Acrobot's 6 dimensions at N = 8 would need 531,441).
#pragma once

#include <vector>

#include <torch/nn/cloneable.h>
#include <torch/nn/pimpl.h>

#include "nets/feature_layer.h"

namespace chdqn {

// The most features it may have.
inline constexpr int64_t kMaxCoupledFourierFeatures = 4096;

class CoupledFourierLayerImpl : public torch::nn::Cloneable<CoupledFourierLayerImpl>,
                                public FeatureLayer {
 public:
  explicit CoupledFourierLayerImpl(FeatureLayerArgs args);
  // Throws std::invalid_argument if (N + 1)^D > kMaxCoupledFourierFeatures.
  void reset() override;
  // [..., D] with values in [-1, 1] -> [..., (N + 1)^D]. Feature m is cos(pi c_m . u) where c_m
  // are the base-(N + 1) digits of m, the first dimension most significant: for D = 2,
  // c = (0,0), (0,1), .., (0,N), (1,0), ..; feature 0 is the constant 1.
  torch::Tensor forward(const torch::Tensor& z) override;
  bool has_fast_features() const override { return true; }
  void fast_features(int64_t k, const float* z, float* out) const override;
  int64_t output_dim() const;

  FeatureLayerArgs args;
  torch::Tensor frequencies;  // buffer [D, (N + 1)^D]: pi * c_m[d] in column m

 private:
  std::vector<float> frequencies_;  // the same, row-major, for fast_features
};
TORCH_MODULE(CoupledFourierLayer);

// (N + 1)^D, saturating at 2^62 instead of overflowing.
int64_t coupled_fourier_feature_count(int64_t obs_dim, int64_t degree);

// [D, (N + 1)^D] row-major: pi * c_m[d], first dimension most significant.
std::vector<float> coupled_fourier_frequencies(int64_t input_dim, int64_t degree);

const BasisSpec& fourier_coupled_basis();

}  // namespace chdqn
