// Which implementation of the Q-network's arithmetic a QNetwork uses (no LibTorch: the config
// layer parses it).
//
//   reference  the per-layer torch::nn modules (BatchedLinear, ReLU, the autograd feature layers):
//              every op a LibTorch op, autograd records ~10 graph nodes per forward
//   fast       the same network as one fused autograd node whose forward and backward call the
//              same BLAS GEMMs as the reference directly (nets/fused_mlp.h), and plain C++ loops
//              for the feature map and for acting (nets/feature_map.h)
//
// Both give the same Q-values and gradients; tests/test_nets.cpp states where they are
// bit-identical and where (the Fourier bases' cos) they agree to a stated tolerance.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace chdqn {

enum class NetworkImplementation { kReference, kFast };

inline std::string to_string(NetworkImplementation impl) {
  return impl == NetworkImplementation::kFast ? "fast" : "reference";
}

inline std::optional<NetworkImplementation> parse_network_implementation(std::string_view s) {
  if (s == "reference") return NetworkImplementation::kReference;
  if (s == "fast") return NetworkImplementation::kFast;
  return std::nullopt;
}

}  // namespace chdqn
