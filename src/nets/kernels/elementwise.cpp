#include "nets/kernels/elementwise.h"

// An AVX-512 clone and a default one of each loop, chosen at load time: elementwise, so both
// give the same bits.
#define CHDQN_VECTOR_CLONES __attribute__((target_clones("avx512f", "default")))

namespace chdqn::kernels {

CHDQN_VECTOR_CLONES void relu_inplace(float* x, int64_t size) {
  for (int64_t i = 0; i < size; ++i) x[i] = x[i] < 0.0F ? 0.0F : x[i];
}

CHDQN_VECTOR_CLONES void relu_backward_inplace(float* g, const float* y, int64_t size) {
  for (int64_t i = 0; i < size; ++i) g[i] = y[i] <= 0.0F ? 0.0F : g[i];
}

CHDQN_VECTOR_CLONES void add_inplace(float* dst, const float* src, int64_t size) {
  for (int64_t i = 0; i < size; ++i) dst[i] = dst[i] + src[i];
}

}  // namespace chdqn::kernels
