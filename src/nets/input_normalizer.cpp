#include "nets/input_normalizer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <torch/torch.h>

namespace chdqn {

NormalizerAffine normalizer_affine(std::span<const double> low, std::span<const double> high) {
  if (low.size() != high.size() || low.empty()) {
    throw std::invalid_argument(
        fmt::format("InputNormalizer: low has {} values and high {}; both need one per dimension",
                    low.size(), high.size()));
  }
  NormalizerAffine a;
  a.scale.resize(low.size());
  a.offset.resize(low.size());
  for (std::size_t i = 0; i < low.size(); ++i) {
    if (!(std::isfinite(low[i]) && std::isfinite(high[i]) && low[i] < high[i])) {
      throw std::invalid_argument(
          fmt::format("InputNormalizer: dimension {} needs finite low < high, got [{}, {}]", i,
                      low[i], high[i]));
    }
    const double scale = 2.0 / (high[i] - low[i]);
    a.scale[i] = static_cast<float>(scale);
    a.offset[i] = static_cast<float>(-1.0 - low[i] * scale);
  }
  return a;
}

int64_t NormalizerAffine::apply(const float* s, float* z) const {
  int64_t clamped = 0;
  for (std::size_t i = 0; i < scale.size(); ++i) {
    float raw = s[i] * scale[i];  // two roundings, as x * scale + offset in LibTorch
    raw = raw + offset[i];
    const float v = std::min(std::max(raw, -1.0F), 1.0F);  // clamp(raw, -1, 1); NaN stays NaN
    if (raw != v) ++clamped;                               // NaN != NaN: counted
    z[i] = v;
  }
  return clamped;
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
