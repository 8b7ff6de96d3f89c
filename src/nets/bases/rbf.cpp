#include "nets/bases/rbf.h"

#include <stdexcept>

#include <fmt/format.h>
#include <torch/torch.h>

namespace chdqn {

RbfLayerImpl::RbfLayerImpl(FeatureLayerArgs args_) : args(std::move(args_)) { reset(); }

void RbfLayerImpl::reset() {
  const int64_t n = args.basis.degree;
  if (n < 1) throw std::invalid_argument(fmt::format("RbfLayer: degree {} < 1", n));
  centres = register_buffer("centres", torch::linspace(-1.0, 1.0, n + 1, torch::kFloat32));
  sigma = args.basis.value("width") * 2.0 / static_cast<double>(n);
}

torch::Tensor RbfLayerImpl::forward(const torch::Tensor& z) {
  const torch::Tensor d = z.unsqueeze(-1) - centres;  // [..., D, N + 1]
  return torch::exp(d.square() * (-0.5 / (sigma * sigma))).flatten(-2);
}

const BasisSpec& rbf_basis() {
  static const BasisSpec kSpec{
      .name = "rbf",
      .module_name = "rbf",
      .label = "rbf",
      .doc =
          "control: Gaussian bumps on N+1 evenly spaced centres per dimension (D·(N+1) "
          "features; N ≥ 1)",
      .keys = {{.name = "width",
                .lo = 0,
                .hi = 1e3,
                .lo_open = true,
                .default_value = 1.0,
                .doc = "the bumps' standard deviation in units of the centres' spacing 2/N"}},
      .feature_count = [](const BasisArgs& a) { return a.obs_dim * (a.degree + 1); },
      .problem = [](const BasisArgs& a) -> std::string {
        return a.degree < 1 ? "rbf needs network.degree >= 1 (N + 1 >= 2 centres)" : "";
      },
      .make_module = make_module_of<RbfLayerImpl>,
  };
  return kSpec;
}

}  // namespace chdqn
