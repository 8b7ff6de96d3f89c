// Which implementation of the Q-network's arithmetic a QNetwork uses (no LibTorch: the config
// layer parses it).
//
//   reference  the per-layer torch::nn modules (BatchedLinear, ReLU, the autograd feature layers):
//              every op a LibTorch op, autograd records ~10 graph nodes per forward
//   fast       the same network as one fused autograd node whose forward and backward call the
//              same BLAS GEMMs as the reference directly (nets/fused_mlp.h), and plain C++ loops
//              for the normaliser, a fixed basis with a kernel and acting (nets/q_network.h)
//
// Both give the same Q-values, gradients and curves bit for bit, for every basis
// (tests/test_nets.cpp). A run config chooses with network.implementation (default fast;
// version-1 configs, whose results were made with the reference, migrate to reference).
#pragma once

#include <string>
#include <string_view>

namespace chdqn {

enum class NetworkImplementation { kReference, kFast };

inline std::string to_string(NetworkImplementation impl) {
  return impl == NetworkImplementation::kFast ? "fast" : "reference";
}

}  // namespace chdqn
