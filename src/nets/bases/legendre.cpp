#include "nets/bases/legendre.h"

#include <stdexcept>
#include <vector>

#include <fmt/format.h>
#include <torch/torch.h>

namespace chdqn {

LegendreLayerImpl::LegendreLayerImpl(FeatureLayerArgs args_) : args(std::move(args_)) { reset(); }

void LegendreLayerImpl::reset() {
  if (args.basis.degree < 0) {
    throw std::invalid_argument(fmt::format("LegendreLayer: degree {} < 0", args.basis.degree));
  }
}

torch::Tensor LegendreLayerImpl::forward(const torch::Tensor& z) {
  const int64_t n = args.basis.degree;
  std::vector<torch::Tensor> p;
  p.reserve(n + 1);
  p.push_back(torch::ones_like(z));
  if (n >= 1) p.push_back(z);
  for (int64_t k = 1; k < n; ++k) {
    // (((2k + 1) z) P_k - k P_{k-1}) / (k + 1), left to right, each op rounded to float
    const auto a = static_cast<double>(2 * k + 1);
    const auto b = static_cast<double>(k);
    const auto c = static_cast<double>(k + 1);
    p.push_back((a * z * p[k] - b * p[k - 1]) / c);
  }
  return torch::stack(p, -1).flatten(-2);
}

void LegendreLayerImpl::fast_features(int64_t, const float* z, float* out) const {
  const int64_t n = args.basis.degree;
  for (int64_t i = 0; i < args.basis.obs_dim; ++i) {
    float* p = out + i * (n + 1);
    p[0] = 1.0F;
    if (n >= 1) p[1] = z[i];
    for (int64_t k = 1; k < n; ++k) {
      float v = static_cast<float>(2 * k + 1) * z[i];  // as forward(): no fused multiply-add
      v = v * p[k];
      const float w = static_cast<float>(k) * p[k - 1];
      v = v - w;
      p[k + 1] = v / static_cast<float>(k + 1);
    }
  }
}

const BasisSpec& legendre_basis() {
  static const BasisSpec kSpec{
      .name = "legendre",
      .module_name = "legendre",
      .label = "legendre",
      .doc = "control: Legendre polynomials P₀…P_N(z) per dimension (chebyshev's shape and count)",
      .feature_count = [](const BasisArgs& a) { return a.obs_dim * (a.degree + 1); },
      .make_module = make_module_of<LegendreLayerImpl>,
  };
  return kSpec;
}

}  // namespace chdqn
