#include "nets/mlp_kernels.h"

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string_view>

namespace chdqn::kernels {
namespace {

// Fortran BLAS, column-major.
using SgemmFn = void (*)(const char* transa, const char* transb, const int* m, const int* n,
                         const int* k, const float* alpha, const float* a, const int* lda,
                         const float* b, const int* ldb, const float* beta, float* c,
                         const int* ldc);

SgemmFn sgemm() {
  static const auto fn = reinterpret_cast<SgemmFn>(dlsym(RTLD_DEFAULT, "sgemm_"));
  if (fn == nullptr) {
    throw std::runtime_error(
        "fast network path: no BLAS sgemm_ in the process (LibTorch without BLAS?); use "
        "network.implementation: reference");
  }
  return fn;
}

// LibTorch's threshold below which bmm / baddbmm use their own loop instead of BLAS.
constexpr int64_t kNaiveBelow = 400;

// Column-major C[mc, nc] = alpha * op(A)[mc, kc] @ op(B)[kc, nc] + beta * C.
void call_sgemm(char ta, char tb, int64_t mc, int64_t nc, int64_t kc, const float* a, int64_t lda,
                const float* b, int64_t ldb, float beta, float* c, int64_t ldc) {
  const int m = static_cast<int>(mc), n = static_cast<int>(nc), k = static_cast<int>(kc);
  const int la = static_cast<int>(lda), lb = static_cast<int>(ldb), lc = static_cast<int>(ldc);
  const float alpha = 1.0F;
  sgemm()(&ta, &tb, &m, &n, &k, &alpha, a, &la, b, &lb, &beta, c, &lc);
}

}  // namespace

bool blas_available() { return dlsym(RTLD_DEFAULT, "sgemm_") != nullptr; }

void linear_forward(int64_t m, int64_t k, int64_t n, const float* a, const float* w,
                    const float* bias, float* c) {
  // baddbmm_out_cpu copies the (expanded) bias into the result, then accumulates with beta = 1.
  for (int64_t i = 0; i < m; ++i) {
    for (int64_t j = 0; j < n; ++j) c[i * n + j] = bias[j];
  }
  if (k * m * n < kNaiveBelow) {
    for (int64_t i = 0; i < m; ++i) {
      for (int64_t j = 0; j < n; ++j) {
        float r = c[i * n + j];
        for (int64_t p = 0; p < k; ++p) r += a[i * k + p] * w[p * n + j];
        c[i * n + j] = r;
      }
    }
    return;
  }
  // Row-major C = A W is column-major C^T = W^T A^T: sgemm("N", "N", n, m, k, W, A).
  call_sgemm('N', 'N', n, m, k, w, n, a, k, 1.0F, c, n);
}

void matmul_at_b(int64_t m, int64_t k, int64_t n, const float* a, const float* g, float* c) {
  // bmm(a^T [k, m], g [m, n]): contraction m.
  if (m * k * n < kNaiveBelow) {
    for (int64_t i = 0; i < k; ++i) {
      for (int64_t j = 0; j < n; ++j) {
        float r = 0.0F;
        for (int64_t p = 0; p < m; ++p) r += a[p * k + i] * g[p * n + j];
        c[i * n + j] = r;
      }
    }
    return;
  }
  call_sgemm('N', 'T', n, k, m, g, n, a, k, 0.0F, c, n);
}

void matmul_a_bt(int64_t m, int64_t n, int64_t k, const float* g, const float* w, float* c) {
  // bmm(g [m, n], w^T [n, k]): contraction n.
  if (n * m * k < kNaiveBelow) {
    for (int64_t i = 0; i < m; ++i) {
      for (int64_t j = 0; j < k; ++j) {
        float r = 0.0F;
        for (int64_t p = 0; p < n; ++p) r += g[i * n + p] * w[j * n + p];
        c[i * k + j] = r;
      }
    }
    return;
  }
  call_sgemm('T', 'N', k, m, n, w, n, g, n, 0.0F, c, k);
}

void relu_inplace(float* x, int64_t size) {
  for (int64_t i = 0; i < size; ++i) x[i] = x[i] < 0.0F ? 0.0F : x[i];
}

void relu_backward_inplace(float* g, const float* y, int64_t size) {
  for (int64_t i = 0; i < size; ++i) g[i] = y[i] <= 0.0F ? 0.0F : g[i];
}

void add_inplace(float* dst, const float* src, int64_t size) {
  for (int64_t i = 0; i < size; ++i) dst[i] = dst[i] + src[i];
}

namespace {

// utils::CeilLog2 of ATen/native/cpu/utils.h.
int64_t ceil_log2(int64_t x) {
  if (x <= 2) return 1;
  return 64 - __builtin_clzll(static_cast<uint64_t>(x) - 1);
}

// multi_row_sum's arithmetic, for `width` lanes side by side (lane c reads p[i * row_stride + c],
// i < size): chunks of level_step rows whose sums cascade through four accumulator levels. The
// lanes are independent, so the loops over them vectorise without changing any lane's sums.
constexpr int64_t kMaxLanes = 64;
void cascade_lanes(const float* p, int64_t row_stride, int64_t size, int64_t width, float* out) {
  constexpr int64_t kLevels = 4;
  const int64_t level_power = std::max(int64_t{4}, ceil_log2(size) / kLevels);
  const int64_t level_step = int64_t{1} << level_power;
  const int64_t level_mask = level_step - 1;
  float acc[kLevels][kMaxLanes] = {};
  int64_t i = 0;
  while (i + level_step <= size) {
    for (int64_t j = 0; j < level_step; ++j, ++i) {
      const float* row = p + i * row_stride;
      for (int64_t c = 0; c < width; ++c) acc[0][c] += row[c];
    }
    for (int64_t j = 1; j < kLevels; ++j) {
      for (int64_t c = 0; c < width; ++c) {
        acc[j][c] += acc[j - 1][c];
        acc[j - 1][c] = 0.0F;
      }
      if ((i & (level_mask << (j * level_power))) != 0) break;
    }
  }
  for (; i < size; ++i) {
    const float* row = p + i * row_stride;
    for (int64_t c = 0; c < width; ++c) acc[0][c] += row[c];
  }
  for (int64_t j = 1; j < kLevels; ++j) {
    for (int64_t c = 0; c < width; ++c) acc[0][c] += acc[j][c];
  }
  for (int64_t c = 0; c < width; ++c) out[c] = acc[0][c];
}

// row_sum's arithmetic for `width` lanes: four interleaved partial sums over the rows (each a
// cascade), the leftover rows added to the first, then the partials added in order.
void interleaved_lanes(const float* p, int64_t row_stride, int64_t size, int64_t width,
                       float* out) {
  constexpr int64_t kIlp = 4;
  const int64_t size_ilp = size / kIlp;
  float partial[kIlp][kMaxLanes];
  for (int64_t k = 0; k < kIlp; ++k) {
    cascade_lanes(p + k * row_stride, kIlp * row_stride, size_ilp, width, partial[k]);
  }
  for (int64_t i = size_ilp * kIlp; i < size; ++i) {
    const float* row = p + i * row_stride;
    for (int64_t c = 0; c < width; ++c) partial[0][c] += row[c];
  }
  for (int64_t k = 1; k < kIlp; ++k) {
    for (int64_t c = 0; c < width; ++c) partial[0][c] += partial[k][c];
  }
  for (int64_t c = 0; c < width; ++c) out[c] = partial[0][c];
}

// Columns [c0, c1) of g [rows, cols] summed over the rows with `sum`, kMaxLanes at a time; the
// output is zero-filled and the sums added to it, as cascade_sum's CastStoreAccumulate does.
template <class LaneSum>
void sum_columns(const float* g, int64_t rows, int64_t cols, int64_t c0, int64_t c1, float* out,
                 LaneSum sum) {
  float lanes[kMaxLanes];
  for (int64_t c = c0; c < c1; c += kMaxLanes) {
    const int64_t width = std::min(kMaxLanes, c1 - c);
    sum(g + c, cols, rows, width, lanes);
    for (int64_t l = 0; l < width; ++l) out[c + l] = 0.0F + lanes[l];
  }
}

using CosFn = float (*)(float);

float std_cos(float x) { return std::cos(x); }

CosFn libtorch_cos() {
  // LibTorch 1.13 picks AVX-512 or AVX2 kernels when the CPU has AVX2 and FMA (and more for
  // AVX-512) unless ATEN_CPU_CAPABILITY says otherwise; both call SLEEF's u10 cosf, which
  // libtorch_cpu loads (libsleef.so.3).
  const char* forced = std::getenv("ATEN_CPU_CAPABILITY");
  const bool vector_kernels = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
                              !(forced != nullptr && std::string_view(forced) == "default");
  if (vector_kernels) {
    if (auto* fn = reinterpret_cast<CosFn>(dlsym(RTLD_DEFAULT, "Sleef_cosf1_u10purecfma"))) {
      return fn;
    }
  }
  return &std_cos;
}

}  // namespace

void sum_rows(const float* g, int64_t rows, int64_t cols, int64_t vec_size, float* out) {
  // cascade_sum's loop over the columns: which columns get multi_row_sum's cascade and which
  // row_sum's interleaved partial sums.
  int64_t j = 0;
  if (cols >= vec_size) {  // vectorized_outer_sum
    const int64_t cascade_end = cols / (4 * vec_size) * (4 * vec_size);
    const int64_t vector_end = cols / vec_size * vec_size;
    sum_columns(g, rows, cols, 0, cascade_end, out, cascade_lanes);
    sum_columns(g, rows, cols, cascade_end, vector_end, out, interleaved_lanes);
    j = vector_end;
  } else {  // scalar_outer_sum
    j = cols / 4 * 4;
    sum_columns(g, rows, cols, 0, j, out, cascade_lanes);
  }
  sum_columns(g, rows, cols, j, cols, out, interleaved_lanes);
}

float cos(float x) {
  static const CosFn fn = libtorch_cos();
  return fn(x);
}

}  // namespace chdqn::kernels
