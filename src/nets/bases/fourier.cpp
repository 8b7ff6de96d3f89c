#include "nets/bases/fourier.h"

#include <numbers>
#include <stdexcept>

#include <fmt/format.h>
#include <torch/torch.h>

#include "nets/kernels/mlp_kernels.h"

namespace chdqn {

std::vector<float> fourier_frequencies(int64_t degree) {
  // torch::arange(N + 1, kFloat32) * (pi / 2): a float tensor times a scalar rounded to float.
  const auto half_pi = static_cast<float>(std::numbers::pi / 2.0);
  std::vector<float> f(static_cast<std::size_t>(degree + 1));
  for (int64_t n = 0; n <= degree; ++n) f[n] = static_cast<float>(n) * half_pi;
  return f;
}

FourierLayerImpl::FourierLayerImpl(FeatureLayerArgs args_) : args(std::move(args_)) { reset(); }

void FourierLayerImpl::reset() {
  const int64_t n = args.basis.degree;
  if (n < 0) throw std::invalid_argument(fmt::format("FourierLayer: degree {} < 0", n));
  frequencies = register_buffer("frequencies",
                                torch::arange(n + 1, torch::kFloat32) * (std::numbers::pi / 2.0));
  frequencies_ = fourier_frequencies(n);
}

torch::Tensor FourierLayerImpl::forward(const torch::Tensor& z) {
  // cos(n pi (z + 1) / 2) = cos(n (pi / 2) (z + 1)): [..., D, 1] * [N + 1] -> [..., D, N + 1].
  return torch::cos((z + 1).unsqueeze(-1) * frequencies).flatten(-2);
}

void FourierLayerImpl::fast_features(int64_t, const float* z, float* out) const {
  const int64_t d = args.basis.obs_dim;
  const int64_t n = args.basis.degree;
  for (int64_t i = 0; i < d; ++i) {  // the arguments u * f_k, then all their cosines
    const float u = z[i] + 1.0F;
    float* t = out + i * (n + 1);
    for (int64_t k = 0; k <= n; ++k) t[k] = u * frequencies_[k];
  }
  kernels::cos_n(out, out, d * (n + 1));
}

const BasisSpec& fourier_basis() {
  static const BasisSpec kSpec{
      .name = "fourier",
      .module_name = "fourier",
      .label = "fourier",
      .doc = "control: cos(nπ(z+1)/2), n = 0…N, per dimension (Chebyshev without the arccos warp)",
      .feature_count = [](const BasisArgs& a) { return a.obs_dim * (a.degree + 1); },
      .make_module = make_module_of<FourierLayerImpl>,
  };
  return kSpec;
}

}  // namespace chdqn
