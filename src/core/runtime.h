// What the process is running on: the BLAS library actually loaded (LibTorch calls
// libblas.so.3, which Debian's alternatives may point at OpenBLAS or the slow reference BLAS),
// its thread count, and LibTorch's thread settings. Reported by `chdqn bench` and summary.json.
#pragma once

#include <exception>
#include <string>

namespace chdqn {

struct RuntimeInfo {
  std::string blas_library;  // resolved path of the loaded libblas (or "not loaded")
  std::string blas_kind;     // "openblas", "reference", or "other"
  // OpenBLAS's kernels (openblas_get_corename: "Haswell", "Cooperlake", ...), "" if not
  // OpenBLAS. They fix the rounding: the committed runs were made with the Haswell kernels
  // (the machines set OPENBLAS_CORETYPE=Haswell), and rerun bit-identically only with them.
  std::string blas_core;
  int blas_threads = -1;   // openblas_get_num_threads(), -1 if unknown
  int torch_threads = -1;  // at::get_num_threads()
  int torch_interop_threads = -1;
  std::string torch_version;
};

// Keeps freed memory in the process instead of returning it to the kernel: LibTorch allocates
// and frees 100-300 KB tensors every step in population mode, which glibc's defaults serve by
// mmap/munmap or by growing and trimming the heap - page faults and zeroing on every step
// (5x slower populations, docs/performance.md). Call first thing in main().
void configure_allocator();

// Limits OpenBLAS (if loaded) and LibTorch to `threads` intra-op threads, one inter-op thread.
void set_compute_threads(int threads);

RuntimeInfo runtime_info();

// The kernels the committed runs were made with, and whether this process uses them.
inline constexpr const char* kReferenceBlasCore = "Haswell";
bool reference_blas_kernels(const RuntimeInfo& info);

// An exception as one line: LibTorch's c10::Error without its backtrace, std::bad_alloc as
// "out of memory".
std::string one_line(const std::exception& e);

// Routes LibTorch warnings to spdlog, dropping the gradient-layout notice that the flat
// parameter buffer (nets/flat_parameters.h) triggers by design. Idempotent.
void install_torch_warning_filter();

}  // namespace chdqn
