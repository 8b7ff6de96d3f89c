// The tail rule shared by the project's AVX-512 loops over floats (nets/bases/fourier_coupled.cpp,
// nets/kernels/mlp_kernels.cpp, nets/kernels/sgemm_haswell.cpp): 16 lanes a vector, and a masked
// last vector for the elements left over.
#pragma once

#include <immintrin.h>

#include <cstdint>

namespace chdqn::avx512 {

inline constexpr int64_t kLanes = 16;

// The lanes of a vector that hold the first `n` of the elements left: all 16 for n >= 16, none
// for n <= 0. (No intrinsics: callable from code built with or without AVX-512.)
inline __mmask16 tail_lanes(int64_t n) {
  if (n <= 0) return 0;
  return n >= kLanes ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1U << n) - 1);
}

}  // namespace chdqn::avx512
