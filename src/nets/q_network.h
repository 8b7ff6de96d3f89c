// QNetwork: the Q-function of every model in this project, as one torch module.
//
//     obs [K, B, D] ─► normaliser ─► basis ─► BatchedLinear ─ [LayerNorm] ─ ReLU ─ ... ─► Q [K, B,
//     A]
//                      (not for basis none,     (nets/bases/: chebyshev, fourier, legendre, rbf,
//                       unless normalize_input)   random_fourier, learned_fourier, chebyshev_kan,
//                       ...)
//
// K is the population: K independent networks (one per seed) held as batched weights, so one
// op serves K agents; K = 1 is an ordinary network and also accepts [B, D] -> [B, A].
//
// The replay memory stores what `features()` returns. For a fixed basis (no parameters) that
// is phi(s) itself, computed once per environment step (Algorithm 1's "use preprocessed
// features"), and `head()` maps phi to Q; for a learned basis (learned_fourier,
// chebyshev_kan) it is the normalised state z, and `head()` runs the basis too, so its
// parameters train with the rest. Weights use LibTorch's default Linear initialisation
// (U(-1/sqrt(fan_in), 1/sqrt(fan_in))), drawn in reset() from the global torch generator and,
// for training, re-drawn per member from that member's seed with `initialize()`; a basis' own
// random draws come from `initialize_basis()` (each member's Stream::kBasis).
//
// Two implementations of the same arithmetic (options.implementation, nets/implementation.h):
// `reference` runs the modules op by op with autograd; `fast` runs the MLP as one fused node
// (nets/fused_mlp.h), the normaliser and a fixed basis that has a kernel as plain loops, and
// the per-step calls below without any tensor op. Both give the same numbers bit for bit
// (tests/test_nets.cpp, tests/test_bases.cpp). Where `fast` has nothing of its own - a basis
// without a kernel, a learned basis, LayerNorm - it runs the reference for that part.
//
// The calls a DQN step makes, with plain buffers in and out: `features_into` (what the replay
// stores, one state per member, with the clamp count), `greedy_actions` (acting), `max_q` (TD
// targets) and `regress` (loss and backward of the gradient step).
#pragma once

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include <torch/arg.h>
#include <torch/nn/cloneable.h>
#include <torch/nn/pimpl.h>
#include <torch/types.h>

#include "core/rng.h"
#include "nets/basis.h"
#include "nets/batched_layer_norm.h"
#include "nets/batched_linear.h"
#include "nets/feature_layer.h"
#include "nets/fused_mlp.h"
#include "nets/implementation.h"
#include "nets/input_normalizer.h"

namespace chdqn {

struct QNetworkOptions {
  QNetworkOptions(int64_t obs_dim, int64_t num_actions)
      : obs_dim_(obs_dim), num_actions_(num_actions) {}
  TORCH_ARG(int64_t, obs_dim);
  TORCH_ARG(int64_t, num_actions);
  TORCH_ARG(std::vector<int64_t>, hidden) = std::vector<int64_t>{64, 64};  // ReLU after each
  TORCH_ARG(std::string, basis) = std::string(kNoBasis);  // a registered basis (nets/basis.h)
  TORCH_ARG(int64_t, degree) = 4;                         // N, for the bases that use it
  TORCH_ARG(BasisValues, basis_values);      // the basis' own keys (missing ones: their defaults)
  TORCH_ARG(std::vector<double>, low);       // normaliser bounds (needed unless basis none and
  TORCH_ARG(std::vector<double>, high);      //   normalize_input false)
  TORCH_ARG(bool, normalize_input) = false;  // basis none only: feed the normalised state
  TORCH_ARG(bool, layer_norm) = false;       // LayerNorm after each hidden Linear, before ReLU
  TORCH_ARG(int64_t, population) = 1;        // K
  TORCH_ARG(NetworkImplementation, implementation) = NetworkImplementation::kReference;
};

// The loss a regression step fits Q(s, a) to its targets with.
struct RegressionLoss {
  bool huber = false;        // false: squared error (y - Q)^2; true: Huber with threshold delta
  double huber_delta = 1.0;  // > 0
};

// Each member's mean loss from its TD errors td = Q(s, a) - y ([K, B] -> [K]): the mean of td^2,
// or of Huber's 0.5 td^2 within delta and delta (|td| - delta / 2) beyond. Written on the TD
// error rather than with torch::huber_loss(q, y), which saves its target y for backward (and a
// y built under InferenceMode cannot be saved). The reference regress() differentiates it.
torch::Tensor regression_loss(const torch::Tensor& td, const RegressionLoss& loss);

// What one call of `features_with_stats` returns.
struct FeatureBatch {
  torch::Tensor features;  // [..., S]
  torch::Tensor clamped;   // [...] int64: state entries the normaliser clamped (0 if none)
};

// The basis arguments (every key of the basis present, defaults filled in) of options.
BasisArgs basis_args(const QNetworkOptions& options);

class QNetworkImpl : public torch::nn::Cloneable<QNetworkImpl> {
 public:
  explicit QNetworkImpl(QNetworkOptions options);
  void reset() override;

  // Re-draws every weight of member k from a generator seeded with member_seeds[k].
  void initialize(std::span<const uint64_t> member_seeds);
  // Re-draws the basis' random state (if it has any) of member k from rngs[k].
  void initialize_basis(std::span<Rng> rngs);

  // obs [K, B, D] (or [B, D] when K = 1) -> Q [K, B, A] (or [B, A]).
  torch::Tensor forward(const torch::Tensor& obs);
  // What the replay stores: phi (a fixed basis) or z (a learned basis), [..., S].
  torch::Tensor features(const torch::Tensor& obs);
  FeatureBatch features_with_stats(const torch::Tensor& obs);
  // Stored features [K, B, S] (or [B, S]) -> Q.
  torch::Tensor head(const torch::Tensor& features);

  // One state per member, obs [K, D] row-major -> stored features [K, S]; clamped[k] (if
  // non-null) receives how many of member k's D entries the normaliser clamped:
  // features_with_stats' numbers.
  void features_into(const float* obs, float* phi, int64_t* clamped = nullptr);
  // Member k's greedy action (the first argmax of Q, as std::max_element) for its one state
  // phi[k * S, (k + 1) * S); q (if non-null) receives the Q-values [K, A]. No autograd is
  // recorded. head()'s Q-values.
  void greedy_actions(const float* phi, int64_t* actions, float* q = nullptr);

  // The network work of one DQN gradient step, both implementations (the reference through
  // autograd, the fast one in one call without it): for every member k,
  //   loss[k] = mean over b of l(Q_k(phi[k, b])[action[k, b]] - target[k, b])
  // and the gradient of sum_k loss[k] added into the parameters' .grad() (zeroed first, by the
  // caller or its hooks.before),
  // exactly what head(phi).gather(2, action.unsqueeze(2)).squeeze(2) -> td = q_sa - y ->
  // td.square() (or Huber: where(|td| <= delta, 0.5 td^2, delta (|td| - delta / 2))) ->
  // .mean(1) -> .sum().backward() computes (the reference runs just that); mean_q[k]
  // receives mean over b of Q(s, a). phi [K, B, S], action [K, B] int64, target [K, B] float.
  // hooks.before(k) runs before anything is added to member k's gradient, hooks.after(k) once
  // it is complete: member by member around each member's backward in the fast implementation
  // where it can (fused_mlp_regress), otherwise every before(k) first and every after(k) last.
  void regress(const torch::Tensor& phi, const torch::Tensor& action, const torch::Tensor& target,
               const RegressionLoss& loss_kind, float* loss, float* mean_q,
               const MemberHooks& hooks = {});
  // out[k * B + b] = max over a of Q_k(phi[k, b])[a], no autograd: head(phi).amax(2).
  void max_q(const torch::Tensor& phi, float* out);

  // S: the width of what features() returns and the replay stores.
  int64_t feature_dim() const { return stored_dim_; }
  // F: the width of the basis' output (phi), the MLP's input (a first-hidden-layer basis: the
  // first hidden width).
  int64_t basis_output_dim() const { return basis_dim_; }
  const BasisSpec& basis_spec() const { return *spec_; }
  bool uses_normalizer() const { return !normalizer_.is_empty(); }
  // Whether the per-step calls run without any tensor op (the fast implementation, a basis
  // whose kernel or absence allows it, no LayerNorm).
  bool runs_direct() const { return direct_; }
  // Trainable parameters of one member (sum of numel / K).
  int64_t parameters_per_member() const;

  QNetworkOptions options;

 private:
  // The basis on z [..., D] (a per-member basis needs [K, B, D] or, K = 1, [B, D]).
  torch::Tensor apply_basis(const torch::Tensor& z);
  // The layers' weights and biases, read at each call: Cloneable::clone() replaces the
  // layers' parameter tensors after reset(), so they cannot be cached.
  void layer_parameters(std::vector<torch::Tensor>& weights,
                        std::vector<torch::Tensor>& biases) const;
  bool fixed_basis() const { return basis_.layer != nullptr && !spec_->learned; }

  const BasisSpec* spec_ = nullptr;
  InputNormalizer normalizer_{nullptr};
  NormalizerAffine affine_;  // the normaliser's arithmetic, for the plain loops
  BasisModule basis_;
  std::vector<BatchedLinear> layers_;
  std::vector<BatchedLayerNorm> norms_;   // one per hidden layer with layer_norm
  BatchedLayerNorm basis_norm_{nullptr};  // after a first-hidden-layer basis, with layer_norm
  std::vector<float> q_scratch_;          // greedy_actions' Q-values
  std::vector<float> z_scratch_;          // normalised states of the plain loops
  FusedMlpScratch mlp_scratch_;           // the fast path's activations and gradients
  int64_t stored_dim_ = 0;
  int64_t basis_dim_ = 0;
  bool fused_head_ = false;  // head() runs the MLP as one fused node (fast, no LayerNorm)
  bool direct_ = false;      // the per-step calls run fused, on the stored features
};
TORCH_MODULE(QNetwork);

// Sum of numel over a module's parameters.
int64_t count_parameters(const torch::nn::Module& module);

}  // namespace chdqn
