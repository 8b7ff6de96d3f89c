// InputNormalizer: the affine map of each state dimension onto [-1, 1], clamped - the first
// step of every basis but `none` (nets/basis.h), and of the `mlp_norm` control.
//
//   s -> z = clamp(s * scale + offset, -1, 1),   scale = 2 / (high - low), offset = -1 - low *
//   scale
//
// Inputs outside [-1, 1] make polynomials explode (T8(2) = 18817), hence the clamp; how often it
// clamps is reported (`clamped`) because heavy clamping silently changes the features. The
// module is the reference; `NormalizerAffine::apply` is the same arithmetic as a plain loop (two
// single-rounding float ops, a clamp), bit for bit, for the per-environment-step path.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <torch/arg.h>
#include <torch/nn/cloneable.h>
#include <torch/nn/pimpl.h>
#include <torch/types.h>

namespace chdqn {

// The normaliser's affine map: scale = 2 / (high - low) and offset = -1 - low * scale in
// double, then rounded to float. Throws std::invalid_argument unless low and high have the same
// non-zero length with finite low < high everywhere.
struct NormalizerAffine {
  std::vector<float> scale;
  std::vector<float> offset;
  // z[i] = clamp(s[i] * scale[i] + offset[i], -1, 1) for the D dimensions; returns how many were
  // clamped (NaN stays NaN and counts as clamped).
  int64_t apply(const float* s, float* z) const;
};
NormalizerAffine normalizer_affine(std::span<const double> low, std::span<const double> high);

struct InputNormalizerOptions {
  InputNormalizerOptions(std::vector<double> low, std::vector<double> high)
      : low_(std::move(low)), high_(std::move(high)) {}
  TORCH_ARG(std::vector<double>, low);   // per-dimension value mapped to -1
  TORCH_ARG(std::vector<double>, high);  // per-dimension value mapped to +1
};

class InputNormalizerImpl : public torch::nn::Cloneable<InputNormalizerImpl> {
 public:
  explicit InputNormalizerImpl(InputNormalizerOptions options);
  void reset() override;
  // [..., D] -> [..., D] in [-1, 1]. NaN stays NaN (it is not clamped into range).
  torch::Tensor forward(const torch::Tensor& x);
  // Number of entries of x whose normalised value lies outside [-1, 1] (or is NaN), summed
  // over the last dimension: [..., D] -> [...] (int64).
  torch::Tensor count_clamped(const torch::Tensor& x);
  // forward(x) and count_clamped(x) in one pass.
  struct Normalized {
    torch::Tensor z;
    torch::Tensor clamped;
  };
  Normalized forward_with_count(const torch::Tensor& x);

  InputNormalizerOptions options;
  torch::Tensor scale;   // buffer [D]: 2 / (high - low)
  torch::Tensor offset;  // buffer [D]: -1 - low * scale

 private:
  torch::Tensor affine(const torch::Tensor& x);
};
TORCH_MODULE(InputNormalizer);

}  // namespace chdqn
