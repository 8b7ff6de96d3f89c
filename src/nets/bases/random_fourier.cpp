#include "nets/bases/random_fourier.h"

#include <numbers>

#include <torch/torch.h>

namespace chdqn {

FourierFeaturesLayerImpl::FourierFeaturesLayerImpl(FeatureLayerArgs args_, bool trainable_)
    : args(std::move(args_)), trainable(trainable_) {
  reset();
}

void FourierFeaturesLayerImpl::reset() {
  const int64_t k = args.population;
  const int64_t d = args.basis.obs_dim;
  const auto m = static_cast<int64_t>(args.basis.value("features"));
  // Shaped here, drawn in initialize() from each member's seed (zeros until then).
  torch::Tensor b = torch::zeros({k, d, m});
  torch::Tensor p = torch::zeros({k, 1, m});
  if (trainable) {
    frequencies = register_parameter("frequencies", b);
    phases = register_parameter("phases", p);
  } else {
    frequencies = register_buffer("frequencies", b);
    phases = register_buffer("phases", p);
  }
}

torch::Tensor FourierFeaturesLayerImpl::forward(const torch::Tensor& z) {
  return torch::cos(torch::baddbmm(phases, z, frequencies));
}

void FourierFeaturesLayerImpl::initialize(std::span<Rng> rngs) {
  torch::NoGradGuard no_grad;
  const double sigma = args.basis.value("sigma");
  const int64_t d = frequencies.size(1);
  const int64_t m = frequencies.size(2);
  for (int64_t k = 0; k < static_cast<int64_t>(rngs.size()); ++k) {
    torch::Tensor fk = frequencies[k];
    torch::Tensor bk = phases[k];
    auto f = fk.accessor<float, 2>();
    for (int64_t i = 0; i < d; ++i) {
      for (int64_t j = 0; j < m; ++j)
        f[i][j] = static_cast<float>(sigma * standard_normal(rngs[k]));
    }
    auto b = bk.accessor<float, 2>();
    for (int64_t j = 0; j < m; ++j) {
      b[0][j] = static_cast<float>(2.0 * std::numbers::pi * rngs[k].uniform01());
    }
  }
}

std::vector<BasisKey> fourier_features_keys() {
  return {{.name = "sigma",
           .lo = 0,
           .hi = 1e3,
           .lo_open = true,
           .default_value = std::numbers::pi,
           .doc = "the standard deviation of B's entries (the frequencies; π: ±2σ spans the "
                  "degree-4 Fourier basis' 0…2π)"},
          {.name = "features",
           .integer = true,
           .lo = 1,
           .hi = 65536,
           .default_for = [](int64_t obs_dim) { return static_cast<double>(obs_dim * 5); },
           .default_doc = "D·5 (chebyshev's count at N = 4)",
           .doc = "M, the number of features"}};
}

const BasisSpec& random_fourier_basis() {
  static const BasisSpec kSpec{
      .name = "random_fourier",
      .module_name = "random_fourier",
      .label = "rff",
      .doc =
          "control: cos(Bz + b), B ~ N(0, σ²) and b ~ U[0, 2π) drawn once per member from its "
          "seed (Yang et al.'s FFN)",
      .uses_degree = false,
      .keys = fourier_features_keys(),
      .feature_count = [](const BasisArgs& a) { return static_cast<int64_t>(a.value("features")); },
      .make_module = [](const FeatureLayerArgs& a) -> std::shared_ptr<torch::nn::Module> {
        return std::make_shared<FourierFeaturesLayerImpl>(a, false);
      },
  };
  return kSpec;
}

}  // namespace chdqn
