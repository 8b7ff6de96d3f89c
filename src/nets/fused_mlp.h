// FusedMlp: the layers of a QNetwork after its feature map (BatchedLinear - ReLU - ... -
// BatchedLinear, K population members) as one unit - the fast implementation's head
// (nets/implementation.h).
//
//   x [K, B, F] ─► h1 = relu(b1 + x W1) ─► h2 = relu(b2 + h1 W2) ─► .. ─► Q = bL + h W_L [K, B, A]
//
// Three entry points:
//   fused_mlp          with autograd recording (grad mode on, a parameter requiring grad) ONE
//                      graph node, FusedMlpFunction, instead of a baddbmm and a relu node per
//                      layer: its forward keeps the hidden activations, its backward computes
//                      every weight, bias and (if needed) input gradient itself; otherwise
//                      (InferenceMode, NoGradGuard) a plain forward, nothing recorded.
//   fused_mlp_inference / fused_mlp_max_q   plain-pointer forwards (acting, TD targets).
//   fused_mlp_regress  the DQN regression step without autograd: forward, Q(s, a), the loss
//                      and its gradient, backward, all in one call (see QNetworkImpl::regress).
//
// Every product is the BLAS call (or naive loop) that LibTorch's baddbmm / bmm make for the
// same shapes (nets/kernels/mlp_kernels.h), ReLU and its gradient the same comparisons, the loss
// and its gradient the same float operations as LibTorch's kernels and autograd formulas, and the
// bias gradients LibTorch's own summation order (kernels::sum_rows, checked against at::sum once
// per process; at::sum itself if the check fails or a reduction would run multi-threaded). So
// Q-values, losses and gradients are bit-identical to the reference modules (tests/test_nets.cpp).
//
// Gradients: when a parameter already has a .grad() tensor (FlatParameters gives each one a
// view of the flat gradient buffer), they are added into it directly, exactly as autograd's
// AccumulateGrad would (`grad += new_grad`); fused_mlp then hands autograd nothing for that
// parameter, otherwise it returns the gradient to autograd as any node does.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include <torch/types.h>

namespace chdqn {

// Reusable buffers of the plain-pointer calls (activations, gradients), grown as needed.
struct FusedMlpScratch {
  std::vector<float> acts, q, dq, grad_a, grad_b, weight_grad, bias_grad, rows;
};

// weights[l] [K, in_l, out_l] and biases[l] [K, 1, out_l], every member's matrix row-major
// (BatchedLinear's parameters, also as views of a FlatParameters buffer); x [K, B, in_0].
torch::Tensor fused_mlp(const torch::Tensor& x, const std::vector<torch::Tensor>& weights,
                        const std::vector<torch::Tensor>& biases);

// Plain-pointer inference: x [K, B, in_0] row-major -> q [K, B, A], no autograd, no tensor op.
void fused_mlp_inference(const float* x, int64_t population, int64_t batch,
                         const std::vector<torch::Tensor>& weights,
                         const std::vector<torch::Tensor>& biases, float* q,
                         FusedMlpScratch& scratch);

// out[k * B + b] = max over actions of Q_k(x[k, b]) for x [K, B, in_0] (float, contiguous), as
// head(x).amax(2) computes it (NaN propagates).
void fused_mlp_max_q(const torch::Tensor& x, const std::vector<torch::Tensor>& weights,
                     const std::vector<torch::Tensor>& biases, float* out,
                     FusedMlpScratch& scratch);

// Called around each member's share of a regression step (fused_mlp_regress): before(k) before
// anything is added to member k's gradient (e.g. to zero it), after(k) once it is complete (e.g.
// its optimizer update). Each is called once for every member, in member order; unset: skipped.
struct MemberHooks {
  std::function<void(int64_t k)> before;
  std::function<void(int64_t k)> after;
};

// The regression step of QNetworkImpl::regress: x [K, B, in_0] float, action [K, B] int64,
// target [K, B] float (all contiguous); huber_delta <= 0 for the squared error. Writes loss[k]
// and mean_q[k] and adds the gradient of sum_k loss_k into the parameters' .grad().
// The hooks run member by member around each member's own forward and backward (while its
// parameters and gradients are in cache) where every parameter's .grad() is a member-major
// buffer (FlatParameters) and the bias sums can be taken per member; otherwise every before(k)
// first and every after(k) at the end.
void fused_mlp_regress(const torch::Tensor& x, const torch::Tensor& action,
                       const torch::Tensor& target, const std::vector<torch::Tensor>& weights,
                       const std::vector<torch::Tensor>& biases, double huber_delta, float* loss,
                       float* mean_q, FusedMlpScratch& scratch, const MemberHooks& hooks = {});

// The vector width (8 or 16) whose summation order kernels::sum_rows found LibTorch's sum to use
// here, or 0 if neither matched (then bias gradients are summed by at::sum). For tests and
// `chdqn bench`.
int64_t fused_mlp_sum_vec_size();

}  // namespace chdqn
