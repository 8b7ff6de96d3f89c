// Fixed (parameter-free) feature maps applied to the state before the MLP:
//
//   InputNormalizer   s -> clamp(2 (s - low) / (high - low) - 1, -1, 1)   per dimension
//   ChebyshevLayer    z -> [T0(z1)..TN(z1), T0(z2)..TN(z2), ...]          Phi(s) of the paper
//   FourierLayer      z -> [cos(0 pi u1)..cos(N pi u1), ...], u = (z + 1) / 2
//   CoupledFourierLayer z -> [cos(pi c . u) for c in {0..N}^D], u = (z + 1) / 2
//
// ChebyshevLayer is Section 3.2 of Yazdannik et al. (../shared/paper): T0 = 1, T1 = x,
// T_{n+1} = 2 x T_n - T_{n-1}, evaluated with torch ops so autograd differentiates it. It has
// no learnable parameters (the paper's CartPole parameter counts imply none). Since
// T_n(x) = cos(n arccos x), FourierLayer is the same basis without the arccos warp: the control
// that isolates what is specific to Chebyshev (Konidaris et al. 2011's uncoupled Fourier basis).
// CoupledFourierLayer is Konidaris et al.'s full Fourier basis, with products of dimensions
// (cos of sums of frequencies); its (N + 1)^D features limit it to few dimensions or low N.
//
// Inputs outside [-1, 1] make the polynomials explode (T8(2) = 18817), hence the clamp; how often
// it clamps is reported (`count_clamped`) because heavy clamping silently changes the features.
#pragma once

#include <cstdint>
#include <vector>

#include <torch/arg.h>
#include <torch/nn/cloneable.h>
#include <torch/nn/pimpl.h>
#include <torch/types.h>

#include "nets/basis.h"

namespace chdqn {

struct ChebyshevLayerOptions {
  explicit ChebyshevLayerOptions(int64_t degree) : degree_(degree) {}
  TORCH_ARG(int64_t, degree);  // N >= 0: features T0..TN per input dimension
};

class ChebyshevLayerImpl : public torch::nn::Cloneable<ChebyshevLayerImpl> {
 public:
  explicit ChebyshevLayerImpl(int64_t degree) : ChebyshevLayerImpl(ChebyshevLayerOptions(degree)) {}
  explicit ChebyshevLayerImpl(ChebyshevLayerOptions options);
  void reset() override;
  // [..., D] with values in [-1, 1] -> [..., D * (N + 1)].
  torch::Tensor forward(const torch::Tensor& x);
  int64_t output_dim(int64_t input_dim) const {
    return basis_feature_count(Basis::kChebyshev, input_dim, options.degree());
  }

  ChebyshevLayerOptions options;
};
TORCH_MODULE(ChebyshevLayer);

struct FourierLayerOptions {
  explicit FourierLayerOptions(int64_t degree) : degree_(degree) {}
  TORCH_ARG(int64_t, degree);  // N >= 0: features cos(n pi (x + 1) / 2), n = 0..N
};

class FourierLayerImpl : public torch::nn::Cloneable<FourierLayerImpl> {
 public:
  explicit FourierLayerImpl(int64_t degree) : FourierLayerImpl(FourierLayerOptions(degree)) {}
  explicit FourierLayerImpl(FourierLayerOptions options);
  void reset() override;
  // [..., D] with values in [-1, 1] -> [..., D * (N + 1)], same layout as ChebyshevLayer.
  torch::Tensor forward(const torch::Tensor& x);
  int64_t output_dim(int64_t input_dim) const {
    return basis_feature_count(Basis::kFourier, input_dim, options.degree());
  }

  FourierLayerOptions options;
  torch::Tensor frequencies;  // buffer [N + 1]: n * pi / 2
};
TORCH_MODULE(FourierLayer);

struct CoupledFourierLayerOptions {
  CoupledFourierLayerOptions(int64_t input_dim, int64_t degree)
      : input_dim_(input_dim), degree_(degree) {}
  TORCH_ARG(int64_t, input_dim);  // D >= 1
  TORCH_ARG(int64_t, degree);     // N >= 0: every coefficient vector c in {0..N}^D
};

class CoupledFourierLayerImpl : public torch::nn::Cloneable<CoupledFourierLayerImpl> {
 public:
  CoupledFourierLayerImpl(int64_t input_dim, int64_t degree)
      : CoupledFourierLayerImpl(CoupledFourierLayerOptions(input_dim, degree)) {}
  explicit CoupledFourierLayerImpl(CoupledFourierLayerOptions options);
  // Throws std::invalid_argument if (N + 1)^D > kMaxCoupledFourierFeatures.
  void reset() override;
  // [..., D] with values in [-1, 1] -> [..., (N + 1)^D]. Feature m is cos(pi c_m . u) where c_m
  // are the base-(N + 1) digits of m, the first dimension most significant: for D = 2,
  // c = (0,0), (0,1), .., (0,N), (1,0), ..; feature 0 is the constant 1.
  torch::Tensor forward(const torch::Tensor& x);
  int64_t output_dim() const;

  CoupledFourierLayerOptions options;
  torch::Tensor frequencies;  // buffer [D, (N + 1)^D]: pi * c_m[d] in column m
};
TORCH_MODULE(CoupledFourierLayer);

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
