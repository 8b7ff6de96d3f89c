// random_fourier: Gaussian random Fourier features of the normalised state (Rahimi & Recht 2007;
// the input layer of Yang et al.'s FFN, ICLR 2022),
//
//   phi = cos(B z + b),   B ~ N(0, sigma^2) [D, M],   b ~ U[0, 2 pi) [M],
//
// drawn once per member from its seed (Stream::kBasis), kept fixed: buffers [K, D, M] and
// [K, 1, M], which clone(), checkpoints (redrawn from the seed) and model.pt carry. M =
// network.random_fourier.features (default D 5, chebyshev's count at N = 4), sigma =
// network.random_fourier.sigma. The same module with B and b trainable is learned_fourier.
#pragma once

#include <torch/nn/cloneable.h>
#include <torch/nn/pimpl.h>

#include "nets/feature_layer.h"

namespace chdqn {

class FourierFeaturesLayerImpl : public torch::nn::Cloneable<FourierFeaturesLayerImpl>,
                                 public FeatureLayer {
 public:
  // `trainable`: B and b are parameters (learned_fourier), else buffers (random_fourier). The
  // keys are read from args under `key_prefix` ("random_fourier" or "learned_fourier").
  FourierFeaturesLayerImpl(FeatureLayerArgs args, bool trainable);
  void reset() override;
  // z [K, B, D] -> cos(z B_k + b_k) [K, B, M].
  torch::Tensor forward(const torch::Tensor& z) override;
  void initialize(std::span<Rng> rngs) override;

  FeatureLayerArgs args;
  bool trainable;
  torch::Tensor frequencies;  // [K, D, M]
  torch::Tensor phases;       // [K, 1, M]
};
TORCH_MODULE(FourierFeaturesLayer);

// The keys random_fourier and learned_fourier share: sigma and features.
std::vector<BasisKey> fourier_features_keys();

const BasisSpec& random_fourier_basis();

}  // namespace chdqn
