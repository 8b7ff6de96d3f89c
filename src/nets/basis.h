// The feature bases a QNetwork can put before its MLP (no LibTorch: the config layer uses it).
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace chdqn {

enum class Basis {
  kNone,            // raw (or, with normalize_input, normalised) state: the standard DQN
  kChebyshev,       // Ch-DQN: T0..TN of the normalised state (the paper's Phi(s))
  kFourier,         // cos(n pi (z + 1) / 2), n = 0..N: Chebyshev without the arccos warp
  kFourierCoupled,  // cos(pi c . (z + 1) / 2), c in {0..N}^D: Konidaris et al. 2011's basis
};

// The coupled Fourier basis has (N + 1)^D features; beyond this many it is refused (Acrobot's
// 6 dimensions at N = 8 would need 531,441).
inline constexpr int64_t kMaxCoupledFourierFeatures = 4096;

// Features per state of a basis on `obs_dim` inputs at `degree` N; for kFourierCoupled a value
// above kMaxCoupledFourierFeatures means "too many" (the count saturates instead of overflowing).
inline int64_t basis_feature_count(Basis basis, int64_t obs_dim, int64_t degree) {
  switch (basis) {
    case Basis::kNone:
      return obs_dim;
    case Basis::kChebyshev:
    case Basis::kFourier:
      return obs_dim * (degree + 1);
    case Basis::kFourierCoupled: {
      int64_t n = 1;
      for (int64_t d = 0; d < obs_dim && n <= kMaxCoupledFourierFeatures; ++d) n *= degree + 1;
      return n;
    }
  }
  throw std::logic_error("basis_feature_count: not a basis");
}

inline std::string to_string(Basis basis) {
  switch (basis) {
    case Basis::kNone:
      return "none";
    case Basis::kChebyshev:
      return "chebyshev";
    case Basis::kFourier:
      return "fourier";
    case Basis::kFourierCoupled:
      return "fourier_coupled";
  }
  return "?";
}

inline std::optional<Basis> parse_basis(std::string_view s) {
  if (s == "none") return Basis::kNone;
  if (s == "chebyshev") return Basis::kChebyshev;
  if (s == "fourier") return Basis::kFourier;
  if (s == "fourier_coupled") return Basis::kFourierCoupled;
  return std::nullopt;
}

}  // namespace chdqn
