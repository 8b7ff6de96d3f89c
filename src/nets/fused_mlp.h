// FusedMlp: the layers of a QNetwork after its feature map (BatchedLinear - ReLU - ... -
// BatchedLinear, K population members) as one unit - the fast implementation's head
// (nets/implementation.h).
//
//   x [K, B, F] ─► h1 = relu(b1 + x W1) ─► h2 = relu(b2 + h1 W2) ─► .. ─► Q = bL + h W_L [K, B, A]
//
// With autograd recording (grad mode on, a parameter requiring grad) it is ONE graph node,
// FusedMlpFunction, instead of a baddbmm and a relu node per layer: its forward keeps the
// hidden activations, its backward computes every weight, bias and (if needed) input gradient
// itself. Otherwise (InferenceMode, NoGradGuard: targets and acting) nothing is recorded.
// Every product is the BLAS call (or naive loop) that LibTorch's baddbmm / bmm make for the
// same shapes (nets/mlp_kernels.h), ReLU and its gradient the same comparisons, and bias
// gradients LibTorch's own sum over the batch, so Q-values and gradients are bit-identical to
// the reference modules (with one thread, as the project runs; tests/test_nets.cpp).
//
// Gradients: when a parameter already has a .grad() tensor (FlatParameters gives each one a
// view of the flat gradient buffer), the backward adds its gradient into it directly, exactly
// as autograd's AccumulateGrad would (`grad += new_grad`), and hands autograd nothing for that
// parameter; otherwise it returns the gradient to autograd as any node does.
#pragma once

#include <cstdint>
#include <vector>

#include <torch/types.h>

namespace chdqn {

// weights[l] [K, in_l, out_l] and biases[l] [K, 1, out_l], every member's matrix row-major
// (BatchedLinear's parameters, also as views of a FlatParameters buffer); x [K, B, in_0].
torch::Tensor fused_mlp(const torch::Tensor& x, const std::vector<torch::Tensor>& weights,
                        const std::vector<torch::Tensor>& biases);

// Plain-pointer inference: x [K, B, in_0] row-major -> q [K, B, A], no autograd, no tensor op
// (the acting step's forward). `scratch` holds the hidden activations (resized as needed).
void fused_mlp_inference(const float* x, int64_t population, int64_t batch,
                         const std::vector<torch::Tensor>& weights,
                         const std::vector<torch::Tensor>& biases, float* q,
                         std::vector<float>& scratch);

}  // namespace chdqn
