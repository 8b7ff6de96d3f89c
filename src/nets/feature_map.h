// FeatureMap: the fixed feature map phi(s) of a QNetwork (normaliser + basis, features.h) for
// one state at a time, in plain C++ loops (no LibTorch: the per-environment-step path of the
// fast implementation, nets/implementation.h).
//
//   obs [D] ──► z = clamp(s * scale + offset, -1, 1) ──► basis ──► phi [F]   (+ clamp count)
//
// It computes what the tensor modules compute, operation for operation, so phi is
// bit-identical to InputNormalizer + the basis layer for every basis (tests/test_nets.cpp): the
// normaliser as two single-rounding float ops (mul, add) and a clamp, Chebyshev as
// (2 z) T_{n-1} - T_{n-2} in float, cos as LibTorch's kernel evaluates it (kernels::cos: SLEEF),
// and the coupled basis' dot products c . u as the fused multiply-adds of the BLAS GEMM that
// torch::matmul calls (OpenBLAS's kernels accumulate over the D dimensions in order with FMA).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "nets/basis.h"

namespace chdqn {

// The normaliser's affine map, s -> s * scale + offset, mapping [low, high] to [-1, 1]: scale =
// 2 / (high - low) and offset = -1 - low * scale in double, then rounded to float. Throws
// std::invalid_argument unless low and high have the same non-zero length with finite
// low < high everywhere. InputNormalizer and FeatureMap both use it.
struct NormalizerAffine {
  std::vector<float> scale;
  std::vector<float> offset;
};
NormalizerAffine normalizer_affine(std::span<const double> low, std::span<const double> high);

struct FeatureMapOptions {
  Basis basis = Basis::kNone;
  int64_t obs_dim = 0;
  int64_t degree = 0;             // N, for chebyshev / fourier / fourier_coupled
  bool normalize = false;         // normalise before the basis (always, unless basis none)
  std::vector<double> low, high;  // normaliser bounds, obs_dim values each when normalising
};

class FeatureMap {
 public:
  FeatureMap() = default;
  explicit FeatureMap(const FeatureMapOptions& options);

  int64_t obs_dim() const { return obs_dim_; }
  int64_t feature_dim() const { return feature_dim_; }
  bool normalizes() const { return normalize_; }

  // phi(obs[0, D)) into out[0, F); returns how many of the D entries the normaliser clamped
  // (NaN counts as clamped; 0 without a normaliser).
  int64_t compute(const float* obs, float* out) const;

 private:
  Basis basis_ = Basis::kNone;
  int64_t obs_dim_ = 0;
  int64_t degree_ = 0;
  int64_t feature_dim_ = 0;
  bool normalize_ = false;
  NormalizerAffine affine_;
  std::vector<float> frequencies_;  // fourier: [N + 1] n pi / 2; fourier_coupled: [D, M] pi c
};

// The frequency tables of FourierLayer ([N + 1]: float(n) * float(pi / 2)) and
// CoupledFourierLayer ([D, (N + 1)^D] row-major: pi * c_m[d], first dimension most significant).
std::vector<float> fourier_frequencies(int64_t degree);
std::vector<float> coupled_fourier_frequencies(int64_t input_dim, int64_t degree);

}  // namespace chdqn
