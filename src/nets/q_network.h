// QNetwork: the Q-function of every model in this project, as one torch module.
//
//     obs [K, B, D] ──► features ──► BatchedLinear ─ ReLU ─ ... ─ BatchedLinear ──► Q [K, B, A]
//                       │
//                       ├─ basis none       : raw state (the standard DQN baseline), or the
//                       │                     normalised state if normalize_input (`mlp_norm`)
//                       ├─ basis chebyshev  : InputNormalizer ─ ChebyshevLayer(N)  (Ch-DQN)
//                       ├─ basis fourier    : InputNormalizer ─ FourierLayer(N)    (control)
//                       └─ basis fourier_coupled : InputNormalizer ─ CoupledFourierLayer(D, N)
//
// K is the population: K independent networks (one per seed) held as batched weights, so one
// op serves K agents; K = 1 is an ordinary network and also accepts [B, D] -> [B, A]. The
// feature map has no parameters, so `features()` can run once per environment step and its
// output be stored in the replay memory (Algorithm 1's "use preprocessed features"); `head()`
// maps stored features to Q-values. Weights use LibTorch's default Linear initialisation
// (U(-1/sqrt(fan_in), 1/sqrt(fan_in)) for weights and biases), drawn from the global torch
// generator in reset() and, for training, re-drawn per member from that member's seed with
// `initialize()`.
//
// Two implementations of the same arithmetic (options.implementation, nets/implementation.h):
// `reference` runs the modules above op by op; `fast` runs the MLP as one fused autograd node
// (nets/fused_mlp.h) and the feature map as plain loops (nets/feature_map.h). Every call
// follows the switch, and both give the same numbers bit for bit (tests/test_nets.cpp). Besides
// the tensor calls, the calls a DQN step makes, with plain buffers in and out so that the
// fast path needs no tensor op at all: `features_into` (phi of one state per member, with the
// clamp count), `greedy_actions` (acting), `max_q` (TD targets) and `regress` (loss and
// backward of the gradient step). The parameters, their layout and initialisation are the same
// in both.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <torch/arg.h>
#include <torch/nn/cloneable.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/pimpl.h>
#include <torch/types.h>

#include "nets/basis.h"
#include "nets/batched_linear.h"
#include "nets/feature_map.h"
#include "nets/features.h"
#include "nets/fused_mlp.h"
#include "nets/implementation.h"

namespace chdqn {

struct QNetworkOptions {
  QNetworkOptions(int64_t obs_dim, int64_t num_actions)
      : obs_dim_(obs_dim), num_actions_(num_actions) {}
  TORCH_ARG(int64_t, obs_dim);
  TORCH_ARG(int64_t, num_actions);
  TORCH_ARG(std::vector<int64_t>, hidden) = std::vector<int64_t>{64, 64};  // ReLU after each
  TORCH_ARG(Basis, basis) = Basis::kNone;
  TORCH_ARG(int64_t, degree) = 4;            // N, for chebyshev / fourier / fourier_coupled
  TORCH_ARG(std::vector<double>, low);       // normaliser bounds (needed unless basis none and
  TORCH_ARG(std::vector<double>, high);      //   normalize_input false)
  TORCH_ARG(bool, normalize_input) = false;  // basis none only: feed the normalised state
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
  torch::Tensor features;  // [..., F]
  torch::Tensor clamped;   // [...] int64: state entries the normaliser clamped (0 if none)
};

class QNetworkImpl : public torch::nn::Cloneable<QNetworkImpl> {
 public:
  explicit QNetworkImpl(QNetworkOptions options);
  void reset() override;

  // Re-draws every weight of member k from a generator seeded with member_seeds[k].
  void initialize(std::span<const uint64_t> member_seeds);

  // obs [K, B, D] (or [B, D] when K = 1) -> Q [K, B, A] (or [B, A]).
  torch::Tensor forward(const torch::Tensor& obs);
  torch::Tensor features(const torch::Tensor& obs);
  FeatureBatch features_with_stats(const torch::Tensor& obs);
  torch::Tensor head(const torch::Tensor& features);

  // One state per member, obs [K, D] row-major -> phi [K, F]; clamped[k] (if non-null) receives
  // how many of member k's D entries the normaliser clamped: features_with_stats' numbers
  // (the fast implementation: FeatureMap's loops, no tensor).
  void features_into(const float* obs, float* phi, int64_t* clamped = nullptr);
  // Member k's greedy action (the first argmax of Q, as std::max_element) for its one state
  // phi[k * F, (k + 1) * F); q (if non-null) receives the Q-values [K, A]. No autograd is
  // recorded. head()'s Q-values (the fast implementation: its BLAS calls, no tensor).
  void greedy_actions(const float* phi, int64_t* actions, float* q = nullptr);

  // The network work of one DQN gradient step, both implementations (the reference through
  // autograd, the fast one in one call without it): for every member k,
  //   loss[k] = mean over b of l(Q_k(phi[k, b])[action[k, b]] - target[k, b])
  // and the gradient of sum_k loss[k] added into the parameters' .grad() (zeroed first, by the
  // caller or its hooks.before),
  // exactly what head(phi).gather(2, action.unsqueeze(2)).squeeze(2) -> td = q_sa - y ->
  // td.square() (or Huber: where(|td| <= delta, 0.5 td^2, delta (|td| - delta / 2))) ->
  // .mean(1) -> .sum().backward() computes (the reference runs just that); mean_q[k]
  // receives mean over b of Q(s, a). phi [K, B, F], action [K, B] int64, target [K, B] float.
  // hooks.before(k) runs before anything is added to member k's gradient, hooks.after(k) once
  // it is complete: member by member around each member's backward in the fast implementation
  // where it can (fused_mlp_regress), otherwise every before(k) first and every after(k) last.
  void regress(const torch::Tensor& phi, const torch::Tensor& action, const torch::Tensor& target,
               const RegressionLoss& loss_kind, float* loss, float* mean_q,
               const MemberHooks& hooks = {});
  // out[k * B + b] = max over a of Q_k(phi[k, b])[a], no autograd: head(phi).amax(2).
  void max_q(const torch::Tensor& phi, float* out);

  int64_t feature_dim() const { return feature_dim_; }
  bool uses_normalizer() const { return !normalizer_.is_empty(); }
  // Trainable parameters of one member (sum of numel / K).
  int64_t parameters_per_member() const;

  QNetworkOptions options;

 private:
  torch::Tensor basis(const torch::Tensor& z);  // the basis expansion of normalised input
  // The layers' weights and biases, read at each call: Cloneable::clone() replaces the
  // layers' parameter tensors after reset(), so they cannot be cached.
  void layer_parameters(std::vector<torch::Tensor>& weights,
                        std::vector<torch::Tensor>& biases) const;

  InputNormalizer normalizer_{nullptr};
  ChebyshevLayer chebyshev_{nullptr};
  FourierLayer fourier_{nullptr};
  CoupledFourierLayer coupled_fourier_{nullptr};
  std::vector<BatchedLinear> layers_;
  FeatureMap feature_map_;
  std::vector<float> q_scratch_;  // greedy_actions' Q-values
  FusedMlpScratch mlp_scratch_;   // the fast path's activations and gradients
  int64_t feature_dim_ = 0;
};
TORCH_MODULE(QNetwork);

// Sum of numel over a module's parameters.
int64_t count_parameters(const torch::nn::Module& module);

}  // namespace chdqn
