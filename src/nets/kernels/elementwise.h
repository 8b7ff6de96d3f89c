// The elementwise loops the fast MLP shares with the GEMM emulation's epilogues
// (nets/kernels/mlp_kernels.h, sgemm_haswell.h), as LibTorch 1.13's CPU kernels compute them.
#pragma once

#include <cstdint>

namespace chdqn::kernels {

// x <- max(x, 0) as clamp_min(x, 0) computes it: x < 0 ? 0 : x (NaN and -0 pass through).
void relu_inplace(float* x, int64_t size);
// g <- (y <= 0 ? 0 : g), threshold_backward(g, y, 0) with y the ReLU's output.
void relu_backward_inplace(float* g, const float* y, int64_t size);
// dst += src, element by element (what AccumulateGrad's `grad += new_grad` does).
void add_inplace(float* dst, const float* src, int64_t size);

}  // namespace chdqn::kernels
