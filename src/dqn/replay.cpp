#include "dqn/replay.h"

#include <immintrin.h>
#include <sys/mman.h>

#include <cstdint>
#include <cstring>
#include <new>
#include <stdexcept>

#include <torch/torch.h>

namespace chdqn {
namespace {

// dst row b <- src row rows[b] (rows of `width` floats): masked vector moves for rows of up to
// 16 floats (the raw states and small feature maps, where a memcpy call per row costs more
// than the copy), memcpy otherwise.
__attribute__((target("avx512f"))) void gather_short_rows(const float* src, const int64_t* rows,
                                                          int64_t n, int64_t width, float* dst) {
  const auto lanes = static_cast<__mmask16>((1U << width) - 1);
  for (int64_t b = 0; b < n; ++b) {
    _mm512_mask_storeu_ps(dst + b * width, lanes,
                          _mm512_maskz_loadu_ps(lanes, src + rows[b] * width));
  }
}

void gather_rows(const float* src, const int64_t* rows, int64_t n, int64_t width, float* dst) {
  static const bool avx512 = __builtin_cpu_supports("avx512f");
  if (avx512 && width <= 16) {
    gather_short_rows(src, rows, n, width, dst);
    return;
  }
  const auto nbytes = static_cast<std::size_t>(width) * sizeof(float);
  for (int64_t b = 0; b < n; ++b) std::memcpy(dst + b * width, src + rows[b] * width, nbytes);
}

// A zero-filled tensor on memory the kernel may back with transparent huge pages: a fresh
// anonymous mapping aligned to 2 MiB, advised MADV_HUGEPAGE (only advice: where THP is off it is
// ordinary memory), then written once as torch::zeros would, so every page is in place from the
// start. The replay rows are read at random (a gather of B rows per member and step): 2 MiB pages
// spare a TLB miss per row and ~500x fewer page faults while filling. Small tensors: torch::zeros.
torch::Tensor zeros_huge_pages(c10::IntArrayRef sizes, torch::ScalarType dtype) {
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  int64_t numel = 1;
  for (const int64_t d : sizes) numel *= d;
  const auto bytes = static_cast<std::size_t>(numel) * c10::elementSize(dtype);
  if (bytes < 2 * kHuge) return torch::zeros(sizes, dtype);
  const std::size_t length = (bytes + kHuge - 1) / kHuge * kHuge + kHuge;  // room to align
  void* base = mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (base == MAP_FAILED) throw std::bad_alloc();
  const auto address = reinterpret_cast<std::uintptr_t>(base);
  auto* aligned = reinterpret_cast<void*>((address + kHuge - 1) / kHuge * kHuge);
  madvise(aligned, length - (reinterpret_cast<std::uintptr_t>(aligned) - address), MADV_HUGEPAGE);
  std::memset(aligned, 0, bytes);
  return torch::from_blob(
      aligned, sizes, [base, length](void*) { munmap(base, length); },
      torch::TensorOptions().dtype(dtype));
}

}  // namespace

ReplayMemory::ReplayMemory(int64_t population, int64_t capacity, int64_t feature_dim,
                           int64_t batch_size)
    : population_(population),
      capacity_(capacity),
      feature_dim_(feature_dim),
      batch_size_(batch_size) {
  if (population < 1 || capacity < 1 || feature_dim < 1 || batch_size < 1) {
    throw std::invalid_argument("ReplayMemory: population, capacity, feature_dim, batch > 0");
  }
  phi_ = zeros_huge_pages({population, capacity, feature_dim}, torch::kFloat);
  next_phi_ = zeros_huge_pages({population, capacity, feature_dim}, torch::kFloat);
  action_ = zeros_huge_pages({population, capacity}, torch::kInt64);
  reward_ = zeros_huge_pages({population, capacity}, torch::kFloat);
  terminated_ = zeros_huge_pages({population, capacity}, torch::kBool);
  batch_ = ReplayBatch{torch::zeros({population, batch_size, feature_dim}),
                       torch::zeros({population, batch_size}, torch::kInt64),
                       torch::zeros({population, batch_size}),
                       torch::zeros({population, batch_size, feature_dim}),
                       torch::zeros({population, batch_size}, torch::kBool)};
}

int64_t ReplayMemory::bytes() const {
  return population_ * capacity_ *
         (2 * feature_dim_ * static_cast<int64_t>(sizeof(float)) + 8 + 4 + 1);
}

void ReplayMemory::store(int64_t k, const float* phi, int64_t action, float reward,
                         const float* next_phi, bool terminated) {
  const int64_t row = k * capacity_ + position_;
  const auto nbytes = static_cast<std::size_t>(feature_dim_) * sizeof(float);
  std::memcpy(phi_.data_ptr<float>() + row * feature_dim_, phi, nbytes);
  std::memcpy(next_phi_.data_ptr<float>() + row * feature_dim_, next_phi, nbytes);
  action_.data_ptr<int64_t>()[row] = action;
  reward_.data_ptr<float>()[row] = reward;
  terminated_.data_ptr<bool>()[row] = terminated;
}

void ReplayMemory::advance() {
  position_ = (position_ + 1) % capacity_;
  if (size_ < capacity_) ++size_;
}

const ReplayBatch& ReplayMemory::sample(std::span<Rng> rngs) {
  if (static_cast<int64_t>(rngs.size()) != population_) {
    throw std::invalid_argument("ReplayMemory::sample: one generator per member");
  }
  if (size_ == 0) throw std::logic_error("ReplayMemory::sample: the memory is empty");
  const float* phi = phi_.data_ptr<float>();
  const float* next_phi = next_phi_.data_ptr<float>();
  const int64_t* action = action_.data_ptr<int64_t>();
  const float* reward = reward_.data_ptr<float>();
  const bool* term = terminated_.data_ptr<bool>();
  float* bphi = batch_.phi.data_ptr<float>();
  float* bnext = batch_.next_phi.data_ptr<float>();
  int64_t* baction = batch_.action.data_ptr<int64_t>();
  float* breward = batch_.reward.data_ptr<float>();
  bool* bterm = batch_.terminated.data_ptr<bool>();
  rows_.resize(static_cast<std::size_t>(batch_size_));
  for (int64_t k = 0; k < population_; ++k) {
    // The member's draws first (in order), their rows fetched into cache while the rest are
    // drawn: the copies below then seldom wait for memory.
    for (int64_t b = 0; b < batch_size_; ++b) {
      const int64_t row =
          k * capacity_ + static_cast<int64_t>(rngs[k].uniform_int(static_cast<uint64_t>(size_)));
      rows_[b] = row;
      __builtin_prefetch(phi + row * feature_dim_);
      __builtin_prefetch(next_phi + row * feature_dim_);
    }
    const int64_t first = k * batch_size_;
    gather_rows(phi, rows_.data(), batch_size_, feature_dim_, bphi + first * feature_dim_);
    gather_rows(next_phi, rows_.data(), batch_size_, feature_dim_, bnext + first * feature_dim_);
    for (int64_t b = 0; b < batch_size_; ++b) {
      const int64_t row = rows_[b];
      const int64_t out = first + b;
      baction[out] = action[row];
      breward[out] = reward[row];
      bterm[out] = term[row];
    }
  }
  return batch_;
}

}  // namespace chdqn
