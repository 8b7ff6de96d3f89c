#include "nets/kernels/mlp_kernels.h"

#include <dlfcn.h>
#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <string_view>
#include <tuple>
#include <vector>

#include "nets/kernels/avx512_lanes.h"
#include "nets/kernels/sgemm_haswell.h"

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

// Element-wise loops whose lanes are independent (each element's operations in the same order
// whatever the vector width) are built for AVX-512 as well as the baseline, picked at load time.
#define CHDQN_VECTOR_CLONES __attribute__((target_clones("avx512f", "default")))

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

// The three products, each as the BLAS call LibTorch makes for it.
enum class Product { kForward, kAtB, kABt };

// Row-major c[m, n] = bias + a[m, k] @ w[k, n]                    (baddbmm_out_cpu)
void blas_forward(int64_t m, int64_t k, int64_t n, const float* a, const float* w,
                  const float* bias, float* c) {
  for (int64_t i = 0; i < m; ++i) std::copy_n(bias, n, c + i * n);
  // Row-major C = A W is column-major C^T = W^T A^T: sgemm("N", "N", n, m, k, W, A).
  call_sgemm('N', 'N', n, m, k, w, n, a, k, 1.0F, c, n);
}
// c[k, n] = a[m, k]^T @ g[m, n]: bmm(a^T, g), contraction m.
void blas_at_b(int64_t m, int64_t k, int64_t n, const float* a, const float* g, float* c) {
  call_sgemm('N', 'T', n, k, m, g, n, a, k, 0.0F, c, n);
}
// c[m, k] = g[m, n] @ w[k, n]^T: bmm(g, w^T), contraction n.
void blas_a_bt(int64_t m, int64_t n, int64_t k, const float* g, const float* w, float* c) {
  call_sgemm('T', 'N', k, m, n, w, n, g, n, 0.0F, c, k);
}

// The emulation's view of the products (C[rows, cols], contraction depth).
struct Emulated {
  sgemm_haswell::Plan plan;
  bool exact = false;  // gives sgemm_'s bits for this shape
};

int blas_threads() {
  using Fn = int (*)();
  static const auto fn = reinterpret_cast<Fn>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  return fn != nullptr ? fn() : 0;  // 0: not OpenBLAS
}

// Compares the emulation with sgemm_ for one product and shape on random inputs (scaled over
// several orders of magnitude, so that any difference in the order of operations shows).
bool emulation_exact(Product product, int64_t m, int64_t k, int64_t n,
                     const sgemm_haswell::Plan& plan) {
  std::mt19937 gen(20261215);
  std::normal_distribution<float> normal;
  auto fill = [&](std::vector<float>& v) {
    for (float& x : v) x = normal(gen) * std::exp2(static_cast<float>(gen() % 16) - 8.0F);
  };
  std::vector<float> a, b, bias, expected, mine;
  switch (product) {
    case Product::kForward:
      a.resize(m * k), b.resize(k * n), bias.resize(n), expected.resize(m * n);
      fill(a), fill(b), fill(bias);
      blas_forward(m, k, n, a.data(), b.data(), bias.data(), expected.data());
      mine.resize(expected.size());
      sgemm_haswell::gemm(plan, k, a.data(), k, 1, b.data(), n, bias.data(), mine.data());
      break;
    case Product::kAtB:
      a.resize(m * k), b.resize(m * n), expected.resize(k * n);
      fill(a), fill(b);
      blas_at_b(m, k, n, a.data(), b.data(), expected.data());
      mine.resize(expected.size());
      sgemm_haswell::gemm(plan, m, a.data(), 1, k, b.data(), n, nullptr, mine.data());
      break;
    case Product::kABt: {
      a.resize(m * n), b.resize(k * n), expected.resize(m * k);
      fill(a), fill(b);
      blas_a_bt(m, n, k, a.data(), b.data(), expected.data());
      std::vector<float> bt(n * k);
      sgemm_haswell::transpose(b.data(), k, n, bt.data());
      mine.resize(expected.size());
      sgemm_haswell::gemm(plan, n, a.data(), n, 1, bt.data(), k, nullptr, mine.data());
      break;
    }
  }
  return std::memcmp(expected.data(), mine.data(), expected.size() * sizeof(float)) == 0;
}

// The emulation of this product and shape if it is exact here, else nullptr (then sgemm_).
// Checked once per shape and thread; only for a one-thread OpenBLAS on an AVX-512 CPU.
const sgemm_haswell::Plan* emulation(Product product, int64_t m, int64_t k, int64_t n) {
  static const bool cpu = sgemm_haswell::supported();
  if (!cpu || blas_threads() != 1) return nullptr;
  thread_local std::map<std::tuple<Product, int64_t, int64_t, int64_t>, Emulated> shapes;
  const auto key = std::make_tuple(product, m, k, n);
  auto it = shapes.find(key);
  if (it == shapes.end()) {
    Emulated e;
    switch (product) {
      case Product::kForward:
        e.plan = sgemm_haswell::make_plan(m, n);
        break;
      case Product::kAtB:
        e.plan = sgemm_haswell::make_plan(k, n);
        break;
      case Product::kABt:
        e.plan = sgemm_haswell::make_plan(m, k);
        break;
    }
    e.exact = emulation_exact(product, m, k, n, e.plan);
    it = shapes.emplace(key, std::move(e)).first;
  }
  return it->second.exact ? &it->second.plan : nullptr;
}

}  // namespace

bool blas_available() { return dlsym(RTLD_DEFAULT, "sgemm_") != nullptr; }

ProductPath forward_path(int64_t m, int64_t k, int64_t n) {
  if (k * m * n < kNaiveBelow) return ProductPath::kNaive;
  return emulation(Product::kForward, m, k, n) != nullptr ? ProductPath::kEmulated
                                                          : ProductPath::kBlas;
}

void linear_forward(int64_t m, int64_t k, int64_t n, const float* a, const float* w,
                    const float* bias, float* c, bool relu) {
  if (k * m * n < kNaiveBelow) {
    // baddbmm_out_cpu copies the (expanded) bias into the result, then accumulates (beta = 1).
    for (int64_t i = 0; i < m; ++i) {
      for (int64_t j = 0; j < n; ++j) {
        float r = bias[j];
        for (int64_t p = 0; p < k; ++p) r += a[i * k + p] * w[p * n + j];
        c[i * n + j] = r;
      }
    }
  } else if (const auto* plan = emulation(Product::kForward, m, k, n)) {
    sgemm_haswell::gemm(*plan, k, a, k, 1, w, n, bias, c,
                        relu ? sgemm_haswell::Epilogue::kRelu : sgemm_haswell::Epilogue::kNone);
    return;
  } else {
    blas_forward(m, k, n, a, w, bias, c);
  }
  if (relu) relu_inplace(c, m * n);
}

void matmul_at_b(int64_t m, int64_t k, int64_t n, const float* a, const float* g, float* c) {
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
  if (const auto* plan = emulation(Product::kAtB, m, k, n)) {
    sgemm_haswell::gemm(*plan, m, a, 1, k, g, n, nullptr, c);
    return;
  }
  blas_at_b(m, k, n, a, g, c);
}

void matmul_a_bt(int64_t m, int64_t n, int64_t k, const float* g, const float* w, float* c,
                 const float* relu_output) {
  if (n * m * k < kNaiveBelow) {
    for (int64_t i = 0; i < m; ++i) {
      for (int64_t j = 0; j < k; ++j) {
        float r = 0.0F;
        for (int64_t p = 0; p < n; ++p) r += g[i * n + p] * w[j * n + p];
        c[i * k + j] = r;
      }
    }
  } else if (const auto* plan = emulation(Product::kABt, m, k, n)) {
    thread_local std::vector<float> wt;  // w^T [n, k]: the rows the emulation reads
    wt.resize(static_cast<std::size_t>(n * k));
    sgemm_haswell::transpose(w, k, n, wt.data());
    sgemm_haswell::gemm(*plan, n, g, n, 1, wt.data(), k, nullptr, c,
                        relu_output != nullptr ? sgemm_haswell::Epilogue::kReluGrad
                                               : sgemm_haswell::Epilogue::kNone,
                        relu_output);
    return;
  } else {
    blas_a_bt(m, n, k, g, w, c);
  }
  if (relu_output != nullptr) relu_backward_inplace(c, relu_output, m * k);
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
CHDQN_VECTOR_CLONES void cascade_lanes(const float* p, int64_t row_stride, int64_t size,
                                       int64_t width, float* out) {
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
CHDQN_VECTOR_CLONES void interleaved_lanes(const float* p, int64_t row_stride, int64_t size,
                                           int64_t width, float* out) {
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

namespace {

#pragma GCC push_options
#pragma GCC target("avx512f")
using Cos16Fn = __m512 (*)(__m512);

// SLEEF's vector cosf takes its fast argument reduction for all lanes at once when every lane has
// |x| < 125 (TRIGRANGEMAX2f) and a slower one for all lanes otherwise, so a lane's bits can
// depend on the other lanes. Within the range the vector function gives the scalar one's bits
// (SLEEF's purecfma build: every float with |x| < 125 compared, docs/performance.md); a vector
// with any lane outside it (or NaN) is computed one element at a time by `scalar`.
constexpr float kVectorCosRange = 125.0F;

__attribute__((target("avx512f"))) void cos16_loop(Cos16Fn fn, CosFn scalar, const float* x,
                                                   float* out, int64_t n) {
  const __m512 range = _mm512_set1_ps(kVectorCosRange);
  for (int64_t i = 0; i < n; i += avx512::kLanes) {
    const __mmask16 lanes = avx512::tail_lanes(n - i);
    const __m512 v = _mm512_maskz_loadu_ps(lanes, x + i);  // unused lanes: 0, in range
    if (_mm512_cmp_ps_mask(_mm512_abs_ps(v), range, _CMP_LT_OQ) == 0xFFFF) {  // NaN: false
      _mm512_mask_storeu_ps(out + i, lanes, fn(v));
    } else {
      for (int64_t j = i; j < std::min<int64_t>(n, i + avx512::kLanes); ++j) out[j] = scalar(x[j]);
    }
  }
}
#pragma GCC pop_options

// Probe values for the 16-lane cosine: a fine grid over the features' argument range, the
// neighbourhoods of multiples of pi / 2, random bit patterns within the vector range and of
// every exponent, and special values (those out of range take the scalar path).
std::vector<float> cos_probes() {
  std::vector<float> v;
  for (int i = -16384; i <= 16384; ++i) v.push_back(static_cast<float>(i) / 128.0F);
  for (int m = -200; m <= 200; ++m) {
    float x = static_cast<float>(m * 1.5707963267948966);
    for (int s = 0; s < 8; ++s) {
      v.push_back(x);
      x = std::nextafter(x, 1e30F);
    }
  }
  for (const float x :
       {0.0F, -0.0F, 1e-45F, -1e-45F, 1e-38F, 1e30F, -1e30F, 3.4e38F, -3.4e38F,
        std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
        std::numeric_limits<float>::quiet_NaN()}) {
    v.push_back(x);
  }
  std::mt19937 gen(20261215);
  std::vector<float> raw;
  for (int i = 0; i < 65536; ++i) {
    const uint32_t bits = gen();
    float x = 0;
    std::memcpy(&x, &bits, sizeof x);
    raw.push_back(x);
    if (std::isfinite(x)) v.push_back(std::fmod(x, kVectorCosRange));  // full precision, in range
  }
  v.insert(v.end(), raw.begin(), raw.end());
  return v;
}

bool same_cos_bits(float a, float b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// The 16-lane SLEEF cosine if cos() is SLEEF's and it reproduces cos() on the probes.
Cos16Fn vector_cos() {
  if (!__builtin_cpu_supports("avx512f") || libtorch_cos() == &std_cos) return nullptr;
  auto* fn = reinterpret_cast<Cos16Fn>(dlsym(RTLD_DEFAULT, "Sleef_cosf16_u10avx512f"));
  if (fn == nullptr) return nullptr;
  const std::vector<float> probes = cos_probes();
  std::vector<float> out(probes.size());
  cos16_loop(fn, libtorch_cos(), probes.data(), out.data(), static_cast<int64_t>(probes.size()));
  for (std::size_t i = 0; i < probes.size(); ++i) {
    if (!same_cos_bits(out[i], cos(probes[i]))) return nullptr;
  }
  return fn;
}

Cos16Fn cos16() {
  static const Cos16Fn fn = vector_cos();
  return fn;
}

}  // namespace

void cos_n(const float* x, float* out, int64_t n) {
  if (const Cos16Fn fn = cos16()) {
    static const CosFn scalar = libtorch_cos();
    cos16_loop(fn, scalar, x, out, n);
    return;
  }
  for (int64_t i = 0; i < n; ++i) out[i] = cos(x[i]);
}

bool cos_n_vectorized() { return cos16() != nullptr; }

}  // namespace chdqn::kernels
