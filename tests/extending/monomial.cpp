#include "monomial.h"

#include <vector>

#include <torch/torch.h>

namespace chdqn {

torch::Tensor MonomialLayerImpl::forward(const torch::Tensor& z) {
  std::vector<torch::Tensor> p = {torch::ones_like(z)};
  for (int64_t n = 1; n <= args.basis.degree; ++n) p.push_back(p.back() * z);
  return torch::stack(p, -1).flatten(-2);
}

void MonomialLayerImpl::fast_features(int64_t, const float* z, float* out) const {
  const int64_t n = args.basis.degree;
  for (int64_t i = 0; i < args.basis.obs_dim; ++i) {
    float* p = out + i * (n + 1);
    p[0] = 1.0F;
    for (int64_t k = 1; k <= n; ++k) p[k] = p[k - 1] * z[i];  // as forward(): one rounding each
  }
}

const BasisSpec& monomial_basis() {
  static const BasisSpec kSpec{
      .name = "monomial",
      .module_name = "monomial",
      .label = "mono",
      .doc = "example: the powers z⁰…z^N per dimension",
      .feature_count = [](const BasisArgs& a) { return a.obs_dim * (a.degree + 1); },
      .make_module = make_module_of<MonomialLayerImpl>,
  };
  return kSpec;
}

}  // namespace chdqn
