// learned_fourier: random_fourier's map cos(B z + b) with B and b trained with the network (Li &
// Pathak 2021's learned Fourier features): initialised as random_fourier draws them, from the
// member's seed, then updated by Adam with every other weight. Its parameters are part of the
// flat parameter buffer (checkpoints, the target network's copy, model.pt).
#include <torch/torch.h>

#include "nets/bases/random_fourier.h"

namespace chdqn {

const BasisSpec& learned_fourier_basis() {
  static const BasisSpec kSpec{
      .name = "learned_fourier",
      .module_name = "learned_fourier",
      .label = "lff",
      .doc = "control: random_fourier's cos(Bz + b) with B and b learned (Li & Pathak 2021)",
      .uses_degree = false,
      .learned = true,
      .keys = fourier_features_keys(),
      .feature_count = [](const BasisArgs& a) { return static_cast<int64_t>(a.value("features")); },
      .parameter_count =
          [](const BasisArgs& a) {
            return (a.obs_dim + 1) * static_cast<int64_t>(a.value("features"));
          },
      .make_module = [](const FeatureLayerArgs& a) -> std::shared_ptr<torch::nn::Module> {
        return std::make_shared<FourierFeaturesLayerImpl>(a, true);
      },
  };
  return kSpec;
}

}  // namespace chdqn
