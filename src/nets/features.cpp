#include "nets/features.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>
#include <torch/torch.h>

#include "nets/feature_map.h"

namespace chdqn {

ChebyshevLayerImpl::ChebyshevLayerImpl(ChebyshevLayerOptions options_)
    : options(std::move(options_)) {
  reset();
}

void ChebyshevLayerImpl::reset() {
  if (options.degree() < 0) {
    throw std::invalid_argument(fmt::format("ChebyshevLayer: degree {} < 0", options.degree()));
  }
}

torch::Tensor ChebyshevLayerImpl::forward(const torch::Tensor& x) {
  const int64_t n = options.degree();
  std::vector<torch::Tensor> t;
  t.reserve(n + 1);
  t.push_back(torch::ones_like(x));
  if (n >= 1) t.push_back(x);
  if (n >= 2) {
    const torch::Tensor two_x = 2 * x;  // (2 x) T_n - T_{n-1}, evaluated left to right
    for (int64_t k = 2; k <= n; ++k) t.push_back(two_x * t[k - 1] - t[k - 2]);
  }
  // stack -> [..., D, N + 1]; flatten -> [..., D * (N + 1)] ordered T0(x1)..TN(x1), T0(x2)...
  return torch::stack(t, -1).flatten(-2);
}

FourierLayerImpl::FourierLayerImpl(FourierLayerOptions options_) : options(std::move(options_)) {
  reset();
}

void FourierLayerImpl::reset() {
  if (options.degree() < 0) {
    throw std::invalid_argument(fmt::format("FourierLayer: degree {} < 0", options.degree()));
  }
  frequencies =
      register_buffer("frequencies", torch::arange(options.degree() + 1, torch::kFloat32) *
                                         (std::numbers::pi / 2.0));
}

torch::Tensor FourierLayerImpl::forward(const torch::Tensor& x) {
  // cos(n pi (x + 1) / 2) = cos(n (pi / 2) (x + 1)): [..., D, 1] * [N + 1] -> [..., D, N + 1].
  return torch::cos((x + 1).unsqueeze(-1) * frequencies).flatten(-2);
}

CoupledFourierLayerImpl::CoupledFourierLayerImpl(CoupledFourierLayerOptions options_)
    : options(std::move(options_)) {
  reset();
}

int64_t CoupledFourierLayerImpl::output_dim() const {
  return basis_feature_count(Basis::kFourierCoupled, options.input_dim(), options.degree());
}

void CoupledFourierLayerImpl::reset() {
  const int64_t d = options.input_dim();
  const int64_t n = options.degree();
  if (d < 1 || n < 0) {
    throw std::invalid_argument(fmt::format(
        "CoupledFourierLayer: needs input_dim >= 1 and degree >= 0 (got {}, {})", d, n));
  }
  const int64_t m = output_dim();
  if (m > kMaxCoupledFourierFeatures) {
    throw std::invalid_argument(
        fmt::format("CoupledFourierLayer: (degree + 1)^input_dim = {}^{} features, more than {}",
                    n + 1, d, kMaxCoupledFourierFeatures));
  }
  const std::vector<float> c = coupled_fourier_frequencies(d, n);
  frequencies = register_buffer("frequencies", torch::tensor(c).reshape({d, m}));
}

torch::Tensor CoupledFourierLayerImpl::forward(const torch::Tensor& x) {
  // u = (x + 1) / 2 in [0, 1]^D; [..., D] @ [D, M] -> pi c_m . u for every m.
  return torch::cos(torch::matmul((x + 1) * 0.5, frequencies));
}

InputNormalizerImpl::InputNormalizerImpl(InputNormalizerOptions options_)
    : options(std::move(options_)) {
  reset();
}

void InputNormalizerImpl::reset() {
  const NormalizerAffine a = normalizer_affine(options.low(), options.high());  // validates
  const auto n = static_cast<int64_t>(a.scale.size());
  scale = register_buffer("scale", torch::tensor(a.scale).reshape({n}));
  offset = register_buffer("offset", torch::tensor(a.offset).reshape({n}));
}

torch::Tensor InputNormalizerImpl::affine(const torch::Tensor& x) {
  // Two single-rounding ops (not a fused addcmul) so every element is computed the same way
  // whatever its position in a vectorised loop.
  return x * scale + offset;
}

torch::Tensor InputNormalizerImpl::forward(const torch::Tensor& x) {
  return torch::clamp(affine(x), -1.0, 1.0);
}

torch::Tensor InputNormalizerImpl::count_clamped(const torch::Tensor& x) {
  return forward_with_count(x).clamped;
}

InputNormalizerImpl::Normalized InputNormalizerImpl::forward_with_count(const torch::Tensor& x) {
  const torch::Tensor raw = affine(x);
  torch::Tensor z = torch::clamp(raw, -1.0, 1.0);
  torch::Tensor clamped = raw.ne(z).sum(-1);  // NaN != NaN: counted
  return {z, clamped};
}

}  // namespace chdqn
