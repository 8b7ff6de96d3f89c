// FeatureLayer: what a QNetwork asks of the torch::nn module of its basis (nets/basis.h), and
// the helpers a basis' file uses to register itself.
//
//   z [K, B, D] (normalised state, K members) ──► forward ──► phi [K, B, F]
//
// forward() is the reference: LibTorch ops, so autograd gives the gradients of a learned
// basis (and of anything a test differentiates). A fixed basis may also give a plain-loop
// kernel (fast_features) for the per-environment-step path of the fast implementation; it must
// compute forward()'s numbers bit for bit, which a test checks for every registered basis
// (tests/test_bases.cpp). A basis without one runs forward() on that path instead: correct,
// only slower. Per-member state (a random matrix drawn from each member's seed) lives in
// buffers or parameters with a leading K dimension; clone(), checkpoints and model.pt carry
// them (initialize() draws them; reset() only shapes them).
#pragma once

#include <cstdint>
#include <memory>
#include <span>

#include <torch/nn/cloneable.h>
#include <torch/types.h>

#include "core/rng.h"
#include "nets/basis.h"

namespace chdqn {

class FeatureLayer {
 public:
  virtual ~FeatureLayer() = default;
  // z [K, B, D] in [-1, 1] -> phi [K, B, F].
  virtual torch::Tensor forward(const torch::Tensor& z) = 0;
  // Re-draws member k's random state (a fixed random matrix, a learned basis' initial
  // parameters) from rngs[k] (the member's Stream::kBasis). Bases without any: nothing.
  virtual void initialize(std::span<Rng> rngs) {}
  // Whether fast_features is implemented.
  virtual bool has_fast_features() const { return false; }
  // phi of one state of member k: z [D] -> out [F], forward()'s numbers bit for bit.
  virtual void fast_features(int64_t k, const float* z, float* out) const {}
};

// The module a spec's make_module builds, with its FeatureLayer side.
struct BasisModule {
  std::shared_ptr<torch::nn::Module> module;
  FeatureLayer* layer = nullptr;
};
BasisModule make_basis_module(const BasisSpec& spec, const FeatureLayerArgs& args);

// The spec's make_module for a module class M constructible from FeatureLayerArgs.
template <class M>
std::shared_ptr<torch::nn::Module> make_module_of(const FeatureLayerArgs& args) {
  return std::make_shared<M>(args);
}

// A standard normal draw from an Rng (Box-Muller on two uniforms; the second value unused),
// so a basis' random draws do not depend on LibTorch's generators.
double standard_normal(Rng& rng);

}  // namespace chdqn
