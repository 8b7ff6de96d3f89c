#include "core/runtime.h"

#include <dlfcn.h>
#include <link.h>
#include <malloc.h>

#include <filesystem>

#include <ATen/Parallel.h>
#include <c10/util/Exception.h>
#include <spdlog/spdlog.h>
#include <torch/version.h>

namespace chdqn {
namespace {

int find_blas(dl_phdr_info* info, size_t /*size*/, void* data) {
  const std::string name = info->dlpi_name != nullptr ? info->dlpi_name : "";
  if (name.find("libblas") != std::string::npos || name.find("libopenblas") != std::string::npos) {
    auto* out = static_cast<std::string*>(data);
    if (out->empty()) *out = name;
  }
  return 0;
}

class FilteringWarningHandler : public c10::WarningHandler {
 public:
  void process(const c10::SourceLocation& /*where*/, const std::string& msg,
               const bool /*verbatim*/) override {
    if (msg.find("gradient layout contract") != std::string::npos) return;
    spdlog::warn("LibTorch: {}", msg);
  }
};

}  // namespace

void configure_allocator() {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);  // serve tensors from the heap, not fresh mmaps
  mallopt(M_TRIM_THRESHOLD, 1 << 30);    // and do not hand the heap top back after each step
  mallopt(M_TOP_PAD, 64 << 20);
}

std::string one_line(const std::exception& e) {
  std::string text;
  if (const auto* c10 = dynamic_cast<const c10::Error*>(&e)) {
    text = c10->what_without_backtrace();
  } else if (dynamic_cast<const std::bad_alloc*>(&e) != nullptr) {
    text = "out of memory (std::bad_alloc)";
  } else {
    text = e.what();
  }
  const auto nl = text.find('\n');
  return nl == std::string::npos ? text : text.substr(0, nl);
}

void install_torch_warning_filter() {
  static FilteringWarningHandler handler;
  c10::Warning::set_warning_handler(&handler);
}

void set_compute_threads(int threads) {
  using SetFn = void (*)(int);
  if (auto* fn = reinterpret_cast<SetFn>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) {
    fn(threads);
  }
  at::set_num_threads(threads);
  static bool interop_set = false;  // may only be set once per process
  if (!interop_set) {
    try {
      at::set_num_interop_threads(1);
    } catch (...) {  // already started: leave it
    }
    interop_set = true;
  }
}

RuntimeInfo runtime_info() {
  RuntimeInfo info;
  std::string blas;
  dl_iterate_phdr(find_blas, &blas);
  if (blas.empty()) {
    info.blas_library = "not loaded";
    info.blas_kind = "none";
  } else {
    std::error_code ec;
    const auto real = std::filesystem::canonical(blas, ec);
    info.blas_library = ec ? blas : real.string();
    info.blas_kind = info.blas_library.find("openblas") != std::string::npos ? "openblas"
                     : info.blas_library.find("/blas/") != std::string::npos ? "reference"
                                                                             : "other";
  }
  using GetFn = int (*)();
  if (auto* fn = reinterpret_cast<GetFn>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"))) {
    info.blas_threads = fn();
  }
  using NameFn = char* (*)();
  if (auto* fn = reinterpret_cast<NameFn>(dlsym(RTLD_DEFAULT, "openblas_get_corename"))) {
    if (const char* name = fn()) info.blas_core = name;
  }
  info.torch_threads = at::get_num_threads();
  info.torch_interop_threads = at::get_num_interop_threads();
  info.torch_version = TORCH_VERSION;
  return info;
}

bool reference_blas_kernels(const RuntimeInfo& info) {
  return info.blas_kind == "openblas" && info.blas_core == kReferenceBlasCore;
}

}  // namespace chdqn
