// The arithmetic of OpenBLAS 0.3.21's single-precision GEMM with its Haswell kernels
// (sgemm_kernel_8x4_haswell_2.c under driver/level3/level3.c, one thread) - what LibTorch's
// bmm / baddbmm compute on this project's machines (OPENBLAS_CORETYPE=Haswell) - as AVX-512 loops
// with the same floating-point operations in the same order, so the results are bit-identical
// and about twice as fast for the networks' small shapes (no packing, 16 lanes instead of 8).
//
// What fixes the bits of one output element C[i][j] = init + sum_p A(i, p) B(p, j):
//   * the contraction is cut into blocks of at most Q = 320 (a remainder between Q and 2Q is
//     halved, rounded up to a multiple of 8); each block's sum is added to C in turn;
//   * within a block the kernel accumulates with fused multiply-adds from +0, in p order, either
//     in one chain ("single") or - for the tiles m8n4 and the edge tiles m8n6 of the 12-column
//     kernel - in two chains, even and odd p of the first 8 * floor(L / 8) steps, the rest
//     appended to the even one, and the two chains added ("split");
//   * the block sum is added to C (alpha = 1: fma(sum, 1, C) = sum + C); beta = 0 zeroes C first.
// Which elements are "split" depends only on the output's shape (split_map), through the
// driver's blocking (P = 320, 12 / 4 / rest columns per kernel call) and the kernel's tiling.
//
// Nothing here calls BLAS. nets/mlp_kernels.cpp uses this only after checking, once per shape
// and thread, that it gives the very bits of the process's own sgemm_ (so another BLAS, another
// OpenBLAS kernel, or a multi-threaded BLAS falls back to sgemm_ by itself); tests/test_nets.cpp
// compares it with sgemm_ on the project's shapes and random ones.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

namespace chdqn::sgemm_haswell {

// The contraction blocks [start, start + length) of level3.c for a contraction of `depth`.
std::vector<std::pair<int64_t, int64_t>> depth_blocks(int64_t depth);

// Row-major [rows * cols]: 1 where element (i, j) of a row-major result C[rows, cols] is summed
// in the kernel's two chains. The BLAS call sees C column-major: its M is `cols`, its N `rows`.
std::vector<uint8_t> split_map(int64_t rows, int64_t cols);

// True if this CPU can run gemm() (AVX-512F).
bool supported();

// The per-shape part of gemm(), built once per shape by the caller.
struct Plan {
  int64_t rows = 0, cols = 0, vectors = 0;  // vectors = ceil(cols / 16)
  // The rows grouped by split pattern: order[group_start[g] .. group_start[g + 1]) are the rows
  // of group g, masks[g * vectors + v] the lanes of vector v (columns 16 v ..) they sum split.
  std::vector<int64_t> order, group_start;
  std::vector<uint16_t> masks;
  bool all_single = true;  // no split element
};
Plan make_plan(int64_t rows, int64_t cols);

// What happens to each result before it is stored: nothing, the ReLU (x < 0 ? 0 : x, as
// clamp_min(x, 0)), or the ReLU's gradient given its output y (y <= 0 ? 0 : g, as
// threshold_backward(g, y, 0)) - the next op of the network, fused into the store.
enum class Epilogue { kNone, kRelu, kReluGrad };

// Row-major C[rows, cols] = init + sum over p < depth of A(i, p) * B(p, j), with
// A(i, p) = a[i * a_row + p * a_col], B(p, j) = b[p * ldb + j] and init = bias[j] (baddbmm's
// beta = 1 on a bias-filled C) or 0 (bias == nullptr: beta = 0), then the epilogue (kReluGrad:
// y row-major [rows, cols]). Requires supported().
void gemm(const Plan& plan, int64_t depth, const float* a, int64_t a_row, int64_t a_col,
          const float* b, int64_t ldb, const float* bias, float* c,
          Epilogue epilogue = Epilogue::kNone, const float* y = nullptr);

// t[c * rows + r] = x[r * cols + c] (x [rows, cols] row-major): B for a product with a
// transposed operand (bmm(g, w^T)). Requires supported().
void transpose(const float* x, int64_t rows, int64_t cols, float* t);

// The same arithmetic one element at a time (the tests' second opinion on gemm()).
void gemm_scalar(int64_t rows, int64_t cols, int64_t depth, const float* a, int64_t a_row,
                 int64_t a_col, const float* b, int64_t ldb, const float* bias, float* c);

}  // namespace chdqn::sgemm_haswell
