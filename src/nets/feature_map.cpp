#include "nets/feature_map.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

#include "nets/avx512_lanes.h"
#include "nets/mlp_kernels.h"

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

std::vector<float> fourier_frequencies(int64_t degree) {
  // torch::arange(N + 1, kFloat32) * (pi / 2): a float tensor times a scalar rounded to float.
  const auto half_pi = static_cast<float>(std::numbers::pi / 2.0);
  std::vector<float> f(static_cast<std::size_t>(degree + 1));
  for (int64_t n = 0; n <= degree; ++n) f[n] = static_cast<float>(n) * half_pi;
  return f;
}

std::vector<float> coupled_fourier_frequencies(int64_t input_dim, int64_t degree) {
  const int64_t m = basis_feature_count(Basis::kFourierCoupled, input_dim, degree);
  std::vector<float> c(static_cast<std::size_t>(input_dim * m));
  for (int64_t col = 0; col < m; ++col) {
    int64_t rest = col;
    for (int64_t dim = input_dim - 1; dim >= 0; --dim) {  // the last dimension least significant
      c[dim * m + col] =
          static_cast<float>(static_cast<double>(rest % (degree + 1)) * std::numbers::pi);
      rest /= degree + 1;
    }
  }
  return c;
}

namespace {

// arg[col] = sum over i < d of u[i] * c[i * m + col] for col < m, accumulated over i in order
// from 0 with fused multiply-adds - std::fma(u[i], c, arg) per element - 16 columns at a time.
__attribute__((target("avx512f"))) void coupled_arguments_avx512(const float* u, int64_t d,
                                                                 const float* c, int64_t m,
                                                                 float* arg) {
  for (int64_t col = 0; col < m; col += avx512::kLanes) {
    const __mmask16 lanes = avx512::tail_lanes(m - col);
    __m512 acc = _mm512_setzero_ps();
    for (int64_t i = 0; i < d; ++i) {
      acc =
          _mm512_fmadd_ps(_mm512_set1_ps(u[i]), _mm512_maskz_loadu_ps(lanes, c + i * m + col), acc);
    }
    _mm512_mask_storeu_ps(arg + col, lanes, acc);
  }
}

}  // namespace

FeatureMap::FeatureMap(const FeatureMapOptions& o)
    : basis_(o.basis),
      obs_dim_(o.obs_dim),
      degree_(o.degree),
      feature_dim_(basis_feature_count(o.basis, o.obs_dim, o.degree)),
      normalize_(o.normalize || o.basis != Basis::kNone) {
  if (obs_dim_ < 1 || degree_ < 0) {
    throw std::invalid_argument(
        fmt::format("FeatureMap: needs obs_dim >= 1 and degree >= 0 (got "
                    "{}, {})",
                    obs_dim_, degree_));
  }
  if (basis_ == Basis::kFourierCoupled && feature_dim_ > kMaxCoupledFourierFeatures) {
    throw std::invalid_argument(fmt::format(
        "FeatureMap: (degree + 1)^obs_dim = {}^{} coupled Fourier features, more than {}",
        degree_ + 1, obs_dim_, kMaxCoupledFourierFeatures));
  }
  if (normalize_) {
    if (static_cast<int64_t>(o.low.size()) != obs_dim_ ||
        static_cast<int64_t>(o.high.size()) != obs_dim_) {
      throw std::invalid_argument(
          fmt::format("FeatureMap: normaliser bounds need {} values each (got low {}, high {})",
                      obs_dim_, o.low.size(), o.high.size()));
    }
    affine_ = normalizer_affine(o.low, o.high);
  }
  if (basis_ == Basis::kFourier) frequencies_ = fourier_frequencies(degree_);
  if (basis_ == Basis::kFourierCoupled)
    frequencies_ = coupled_fourier_frequencies(obs_dim_, degree_);
}

int64_t FeatureMap::compute(const float* obs, float* out) const {
  const int64_t d = obs_dim_;
  if (!normalize_) {
    std::copy_n(obs, d, out);
    return 0;
  }
  // z, written where the basis needs it: out[0, D) for none and fourier_coupled (read before it
  // is overwritten), the T1 / first slot of each dimension's block otherwise.
  int64_t clamped = 0;
  const auto normalise = [&](int64_t i) {
    float raw = obs[i] * affine_.scale[i];  // two roundings, as x * scale + offset in LibTorch
    raw = raw + affine_.offset[i];
    const float z = std::min(std::max(raw, -1.0F), 1.0F);  // clamp(raw, -1, 1); NaN stays NaN
    if (raw != z) ++clamped;                               // NaN != NaN: counted
    return z;
  };
  const int64_t n = degree_;
  switch (basis_) {
    case Basis::kNone:
      for (int64_t i = 0; i < d; ++i) out[i] = normalise(i);
      return clamped;
    case Basis::kChebyshev:
      for (int64_t i = 0; i < d; ++i) {
        const float z = normalise(i);
        float* t = out + i * (n + 1);
        t[0] = 1.0F;
        if (n >= 1) t[1] = z;
        const float two_z = 2.0F * z;
        for (int64_t k = 2; k <= n; ++k) {
          float v = two_z * t[k - 1];  // (2 z) T_{k-1} - T_{k-2}: two roundings, no fma
          v = v - t[k - 2];
          t[k] = v;
        }
      }
      return clamped;
    case Basis::kFourier:
      for (int64_t i = 0; i < d; ++i) {  // the arguments u * f_k, then all their cosines
        const float u = normalise(i) + 1.0F;
        float* t = out + i * (n + 1);
        for (int64_t k = 0; k <= n; ++k) t[k] = u * frequencies_[k];
      }
      kernels::cos_n(out, out, d * (n + 1));
      return clamped;
    case Basis::kFourierCoupled: {
      std::vector<float> u(static_cast<std::size_t>(d));
      for (int64_t i = 0; i < d; ++i) {
        float v = normalise(i) + 1.0F;
        u[i] = v * 0.5F;
      }
      const int64_t m = feature_dim_;
      // The GEMM's dot product, accumulated over the D dimensions in order: with fused
      // multiply-adds where the CPU has them (OpenBLAS's Haswell and later kernels), else as a
      // multiply and an add (its older kernels).
      static const bool avx512 = __builtin_cpu_supports("avx512f");
      static const bool fma = __builtin_cpu_supports("fma");
      if (avx512) {
        coupled_arguments_avx512(u.data(), d, frequencies_.data(), m, out);
      } else {
        for (int64_t col = 0; col < m; ++col) {
          float arg = 0.0F;
          for (int64_t i = 0; i < d; ++i) {
            const float c = frequencies_[i * m + col];
            arg = fma ? std::fma(u[i], c, arg) : arg + u[i] * c;
          }
          out[col] = arg;
        }
      }
      kernels::cos_n(out, out, m);
      return clamped;
    }
  }
  // Unreachable for a basis the switch covers (-Werror=switch makes a missing case a build
  // error); an out-of-range value must never leave phi unwritten.
  throw std::logic_error(
      fmt::format("FeatureMap::compute: basis {} has no fast-path loop", static_cast<int>(basis_)));
}

}  // namespace chdqn
