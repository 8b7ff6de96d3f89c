#include "nets/bases/chebyshev_kan.h"

#include <stdexcept>

#include <fmt/format.h>
#include <torch/torch.h>

#include "nets/bases/chebyshev.h"

namespace chdqn {

ChebyshevKanLayerImpl::ChebyshevKanLayerImpl(FeatureLayerArgs args_) : args(std::move(args_)) {
  reset();
}

void ChebyshevKanLayerImpl::reset() {
  const auto& a = args.basis;
  if (a.degree < 0 || a.first_hidden < 1) {
    throw std::invalid_argument(
        fmt::format("ChebyshevKanLayer: needs degree >= 0 and an output width >= 1 (got {}, {})",
                    a.degree, a.first_hidden));
  }
  coefficients = register_parameter(
      "coefficients", torch::zeros({args.population, a.obs_dim * (a.degree + 1), a.first_hidden}));
}

torch::Tensor ChebyshevKanLayerImpl::forward(const torch::Tensor& z) {
  // [K, B, D] -> [K, B, D, N + 1] -> [K, B, D (N + 1)] @ [K, D (N + 1), H]
  const torch::Tensor t = chebyshev_stack(torch::tanh(z), args.basis.degree).flatten(-2);
  return torch::bmm(t, coefficients);
}

void ChebyshevKanLayerImpl::initialize(std::span<Rng> rngs) {
  torch::NoGradGuard no_grad;
  const double std = 1.0 / static_cast<double>(args.basis.obs_dim * (args.basis.degree + 1));
  for (int64_t k = 0; k < static_cast<int64_t>(rngs.size()); ++k) {
    torch::Tensor ck = coefficients[k];
    auto c = ck.accessor<float, 2>();
    for (int64_t i = 0; i < ck.size(0); ++i) {
      for (int64_t j = 0; j < ck.size(1); ++j) {
        c[i][j] = static_cast<float>(std * standard_normal(rngs[k]));
      }
    }
  }
}

const BasisSpec& chebyshev_kan_basis() {
  static const BasisSpec kSpec{
      .name = "chebyshev_kan",
      .module_name = "chebyshev_kan",
      .label = "chebykan",
      .doc =
          "control: a ChebyKAN layer (learned Chebyshev coefficients per edge on tanh(z), no "
          "bias) in place of the first Linear",
      .learned = true,
      .first_hidden_layer = true,
      .feature_count = [](const BasisArgs& a) { return a.first_hidden; },
      .parameter_count =
          [](const BasisArgs& a) { return a.obs_dim * (a.degree + 1) * a.first_hidden; },
      .make_module = make_module_of<ChebyshevKanLayerImpl>,
  };
  return kSpec;
}

}  // namespace chdqn
