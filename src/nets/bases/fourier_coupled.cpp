#include "nets/bases/fourier_coupled.h"

#include <immintrin.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>
#include <torch/torch.h>

#include "nets/kernels/avx512_lanes.h"
#include "nets/kernels/mlp_kernels.h"

namespace chdqn {

int64_t coupled_fourier_feature_count(int64_t obs_dim, int64_t degree) {
  constexpr int64_t kCap = int64_t{1} << 62;
  int64_t n = 1;
  for (int64_t d = 0; d < obs_dim; ++d) n = n > kCap / (degree + 1) ? kCap : n * (degree + 1);
  return n;
}

std::vector<float> coupled_fourier_frequencies(int64_t input_dim, int64_t degree) {
  const int64_t m = coupled_fourier_feature_count(input_dim, degree);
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

CoupledFourierLayerImpl::CoupledFourierLayerImpl(FeatureLayerArgs args_) : args(std::move(args_)) {
  reset();
}

int64_t CoupledFourierLayerImpl::output_dim() const {
  return coupled_fourier_feature_count(args.basis.obs_dim, args.basis.degree);
}

void CoupledFourierLayerImpl::reset() {
  const int64_t d = args.basis.obs_dim;
  const int64_t n = args.basis.degree;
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
  frequencies_ = coupled_fourier_frequencies(d, n);
  frequencies = register_buffer("frequencies", torch::tensor(frequencies_).reshape({d, m}));
}

torch::Tensor CoupledFourierLayerImpl::forward(const torch::Tensor& z) {
  // u = (z + 1) / 2 in [0, 1]^D; [..., D] @ [D, M] -> pi c_m . u for every m.
  return torch::cos(torch::matmul((z + 1) * 0.5, frequencies));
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

void CoupledFourierLayerImpl::fast_features(int64_t, const float* z, float* out) const {
  const int64_t d = args.basis.obs_dim;
  std::vector<float> u(static_cast<std::size_t>(d));
  for (int64_t i = 0; i < d; ++i) {
    float v = z[i] + 1.0F;
    u[i] = v * 0.5F;
  }
  const int64_t m = output_dim();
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
}

const BasisSpec& fourier_coupled_basis() {
  static const BasisSpec kSpec{
      .name = "fourier_coupled",
      .module_name = "coupled_fourier",
      .label = "fourier_coupled",
      .doc =
          "control: Konidaris et al.'s cos(π c·u) for every c ∈ {0…N}^D ((N+1)^D features, at "
          "most 4,096)",
      .feature_count =
          [](const BasisArgs& a) { return coupled_fourier_feature_count(a.obs_dim, a.degree); },
      .max_features = kMaxCoupledFourierFeatures,
      .make_module = make_module_of<CoupledFourierLayerImpl>,
  };
  return kSpec;
}

}  // namespace chdqn
