#include "nets/bases/chebyshev.h"

#include <stdexcept>
#include <vector>

#include <fmt/format.h>
#include <torch/torch.h>

namespace chdqn {

ChebyshevLayerImpl::ChebyshevLayerImpl(FeatureLayerArgs args_) : args(std::move(args_)) { reset(); }

void ChebyshevLayerImpl::reset() {
  if (args.basis.degree < 0) {
    throw std::invalid_argument(fmt::format("ChebyshevLayer: degree {} < 0", args.basis.degree));
  }
}

torch::Tensor chebyshev_stack(const torch::Tensor& z, int64_t n) {
  std::vector<torch::Tensor> t;
  t.reserve(n + 1);
  t.push_back(torch::ones_like(z));
  if (n >= 1) t.push_back(z);
  if (n >= 2) {
    const torch::Tensor two_z = 2 * z;  // (2 z) T_n - T_{n-1}, evaluated left to right
    for (int64_t k = 2; k <= n; ++k) t.push_back(two_z * t[k - 1] - t[k - 2]);
  }
  return torch::stack(t, -1);  // [..., D, N + 1]
}

torch::Tensor ChebyshevLayerImpl::forward(const torch::Tensor& z) {
  // flatten -> [..., D * (N + 1)] ordered T0(z1)..TN(z1), T0(z2)...
  return chebyshev_stack(z, args.basis.degree).flatten(-2);
}

void chebyshev_values(float z, int64_t n, float* t) {
  t[0] = 1.0F;
  if (n >= 1) t[1] = z;
  const float two_z = 2.0F * z;
  for (int64_t k = 2; k <= n; ++k) {
    float v = two_z * t[k - 1];  // (2 z) T_{k-1} - T_{k-2}: two roundings, no fma
    v = v - t[k - 2];
    t[k] = v;
  }
}

void ChebyshevLayerImpl::fast_features(int64_t, const float* z, float* out) const {
  const int64_t n = args.basis.degree;
  for (int64_t i = 0; i < args.basis.obs_dim; ++i) chebyshev_values(z[i], n, out + i * (n + 1));
}

const BasisSpec& chebyshev_basis() {
  static const BasisSpec kSpec{
      .name = "chebyshev",
      .module_name = "chebyshev",
      .label = "cheb",
      .doc = "Ch-DQN, the paper's basis: T₀…T_N(z) per state dimension (D·(N+1) features)",
      .feature_count = [](const BasisArgs& a) { return a.obs_dim * (a.degree + 1); },
      .make_module = make_module_of<ChebyshevLayerImpl>,
  };
  return kSpec;
}

}  // namespace chdqn
