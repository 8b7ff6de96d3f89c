// The feature bases a QNetwork can put before its MLP (no LibTorch: the config layer uses it).
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace chdqn {

enum class Basis {
  kNone,       // raw (or, with normalize_input, normalised) state: the standard DQN
  kChebyshev,  // Ch-DQN: T0..TN of the normalised state (the paper's Phi(s))
  kFourier,    // cos(n pi (z + 1) / 2), n = 0..N: Chebyshev without the arccos warp
};

inline std::string to_string(Basis basis) {
  switch (basis) {
    case Basis::kNone:
      return "none";
    case Basis::kChebyshev:
      return "chebyshev";
    case Basis::kFourier:
      return "fourier";
  }
  return "?";
}

inline std::optional<Basis> parse_basis(std::string_view s) {
  if (s == "none") return Basis::kNone;
  if (s == "chebyshev") return Basis::kChebyshev;
  if (s == "fourier") return Basis::kFourier;
  return std::nullopt;
}

}  // namespace chdqn
