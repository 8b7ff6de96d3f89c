// The arithmetic of one batched linear layer, its ReLU and their gradients for one population
// member, as row-major float loops and BLAS calls that compute exactly what LibTorch 1.13's CPU
// kernels compute for baddbmm / bmm / relu / threshold_backward (no LibTorch here: plain
// pointers, so the fast path pays no dispatcher, TensorIterator or allocation per op).
//
// LibTorch's bmm family splits a batch into one GEMM per member, and
//   * below 400 multiply-adds per member (contraction x rows x cols < 400) runs its own naive
//     triple loop (baddbmm_cpu_kernel): r = bias; r += a[i][k] * b[k][j] for k = 0, 1, ..;
//   * otherwise calls the BLAS sgemm_ that libtorch_cpu is linked against, treating the
//     row-major result as a column-major transposed one (addmm_impl_cpu_).
// These functions make the same choice and the same call (or its emulation, below), so the
// results are bit-identical (tests/test_nets.cpp checks every function against LibTorch for
// the network shapes the project uses and for odd ones). sgemm_ is looked up with
// dlsym(RTLD_DEFAULT): the very function LibTorch calls.
#pragma once

#include <cstdint>

#include "nets/kernels/elementwise.h"  // relu_inplace, relu_backward_inplace, add_inplace

namespace chdqn::kernels {

// True if the BLAS sgemm_ LibTorch uses was found (the fast path needs it).
bool blas_available();

// How a product of a given shape is computed here. Above the naive loop's threshold, on a CPU
// with AVX-512 and a one-thread OpenBLAS, by nets/kernels/sgemm_haswell.h's loops - the arithmetic
// of OpenBLAS 0.3.21's Haswell sgemm - once they have given sgemm_'s very bits for that shape and
// product on random inputs (checked once per shape and thread); otherwise by calling sgemm_.
enum class ProductPath { kNaive, kEmulated, kBlas };
ProductPath forward_path(int64_t m, int64_t k, int64_t n);  // linear_forward's, for reports

// c[m, n] = bias[n] + a[m, k] @ w[k, n]            (baddbmm(bias [1, n], a, w) for one member)
// and, if `relu`, c <- relu(c) (relu_inplace).
void linear_forward(int64_t m, int64_t k, int64_t n, const float* a, const float* w,
                    const float* bias, float* c, bool relu = false);
// c[k, n] = a[m, k]^T @ g[m, n]                       (bmm(a^T, g): the weight gradient)
void matmul_at_b(int64_t m, int64_t k, int64_t n, const float* a, const float* g, float* c);
// c[m, k] = g[m, n] @ w[k, n]^T                       (bmm(g, w^T): the input gradient)
// and, given relu_output [m, k], c <- the ReLU's gradient (relu_backward_inplace).
void matmul_a_bt(int64_t m, int64_t n, int64_t k, const float* g, const float* w, float* c,
                 const float* relu_output = nullptr);
// out[j] = sum over i of g[i * cols + j] (i < rows, j < cols), summed in the order LibTorch
// 1.13's CPU sum kernel (SumKernel.cpp, cascade_sum) uses for a row-major [rows, cols] block
// reduced over its rows - the bias gradient of a batched linear layer - when its vectorised
// kernels hold `vec_size` floats (8: AVX2 / default, 16: AVX-512): a column is summed either in
// 16-row chunks whose partial sums cascade (multi_row_sum), or as four interleaved partial sums
// (row_sum), depending on where it falls among the vector blocks. cols >= 2; one thread (a
// parallel reduction may split differently).
void sum_rows(const float* g, int64_t rows, int64_t cols, int64_t vec_size, float* out);
// cos(x) as LibTorch's CPU kernel computes it: SLEEF's cosf (1.0-ulp variant) on CPUs where
// LibTorch runs its AVX2 / AVX-512 kernels (the scalar FMA build of the same algorithm gives the
// same bits as the vector ones for |x| < 125, the range of the features' arguments; beyond it, or
// next to a NaN, SLEEF's vector functions switch every lane of the vector to a slower reduction,
// so LibTorch's bits there depend on the neighbouring elements), std::cos where it runs its
// default kernels (no AVX2 + FMA, or ATEN_CPU_CAPABILITY=default).
float cos(float x);
// out[i] = cos(x[i]) for i < n (out may be x): the bits of cos(), 16 at a time by SLEEF's
// AVX-512 u10 cosf where cos() is SLEEF's, every lane of the 16 is within |x| < 125 and that
// function has given cos()'s bits on probe values (checked once per process); one at a time
// otherwise.
void cos_n(const float* x, float* out, int64_t n);
// Whether cos_n runs 16 at a time (for tests and reports).
bool cos_n_vectorized();

}  // namespace chdqn::kernels
