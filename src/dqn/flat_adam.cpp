#include "dqn/flat_adam.h"

#include <immintrin.h>

#include <cmath>
#include <cstring>
#include <stdexcept>

#include <torch/torch.h>

namespace chdqn {
namespace {

// One Adam step's constants, as the float scalars LibTorch's kernels see them.
struct AdamScalars {
  float beta1, one_minus_beta1, beta2, one_minus_beta2, sqrt_bias_correction2, eps, neg_step;
};

AdamScalars scalars(const FlatAdamOptions& o, int64_t step) {
  const double bias_correction1 = 1 - std::pow(o.beta1, static_cast<double>(step));
  const double bias_correction2 = 1 - std::pow(o.beta2, static_cast<double>(step));
  return {.beta1 = static_cast<float>(o.beta1),
          .one_minus_beta1 = static_cast<float>(1 - o.beta1),
          .beta2 = static_cast<float>(o.beta2),
          .one_minus_beta2 = static_cast<float>(1 - o.beta2),
          .sqrt_bias_correction2 = static_cast<float>(std::sqrt(bias_correction2)),
          .eps = static_cast<float>(o.eps),
          .neg_step = static_cast<float>(-(o.lr / bias_correction1))};
}

// The step as LibTorch's ops compute it (torch/csrc/api/src/optim/adam.cpp, Adam::step).
void step_ops(torch::Tensor& p, const torch::Tensor& grad, torch::Tensor& exp_avg,
              torch::Tensor& exp_avg_sq, const FlatAdamOptions& o, int64_t step) {
  const double bias_correction1 = 1 - std::pow(o.beta1, static_cast<double>(step));
  const double bias_correction2 = 1 - std::pow(o.beta2, static_cast<double>(step));
  exp_avg.mul_(o.beta1).add_(grad, 1 - o.beta1);
  exp_avg_sq.mul_(o.beta2).addcmul_(grad, grad, 1 - o.beta2);
  const auto denom = (exp_avg_sq.sqrt() / std::sqrt(bias_correction2)).add_(o.eps);
  const double step_size = o.lr / bias_correction1;
  p.addcdiv_(exp_avg, denom, -step_size);
}

// The same float operations element by element, in one pass. LibTorch's kernels compute
//   exp_avg.mul_(b1).add_(g, 1 - b1)          m * b1 + (1 - b1) * g
//   exp_avg_sq.mul_(b2).addcmul_(g, g, 1 - b2)  v * b2 + ((1 - b2) * g) * g
//   sqrt(v) / sqrt(bc2) + eps,  p + (-step * m) / d
// where its compiler may have fused each "+ x * y" into one multiply-add (in the vector body and
// the scalar tail alike; this LibTorch 1.13 build: both); Kernel says which (choose_kernel()).
__attribute__((target("avx512f"))) void step_fused(float* p, const float* g, float* m, float* v,
                                                   int64_t n, const AdamScalars& s,
                                                   FlatAdam::Kernel kernel) {
  const __m512 b1 = _mm512_set1_ps(s.beta1), a1 = _mm512_set1_ps(s.one_minus_beta1);
  const __m512 b2 = _mm512_set1_ps(s.beta2), a2 = _mm512_set1_ps(s.one_minus_beta2);
  const __m512 bc = _mm512_set1_ps(s.sqrt_bias_correction2), eps = _mm512_set1_ps(s.eps);
  const __m512 step = _mm512_set1_ps(s.neg_step);
  for (int64_t i = 0; i < n; i += 16) {
    const __mmask16 lanes = n - i >= 16 ? 0xFFFF : static_cast<__mmask16>((1U << (n - i)) - 1);
    const __m512 gi = _mm512_maskz_loadu_ps(lanes, g + i);
    const __m512 mb = _mm512_mul_ps(_mm512_maskz_loadu_ps(lanes, m + i), b1);
    const __m512 vb = _mm512_mul_ps(_mm512_maskz_loadu_ps(lanes, v + i), b2);
    const __m512 cg = _mm512_mul_ps(a2, gi);
    const __m512 mi =
        kernel.m_fma ? _mm512_fmadd_ps(gi, a1, mb) : _mm512_add_ps(mb, _mm512_mul_ps(a1, gi));
    const __m512 vi =
        kernel.v_fma ? _mm512_fmadd_ps(cg, gi, vb) : _mm512_add_ps(vb, _mm512_mul_ps(cg, gi));
    const __m512 d = _mm512_add_ps(_mm512_div_ps(_mm512_sqrt_ps(vi), bc), eps);
    const __m512 pi = _mm512_add_ps(_mm512_maskz_loadu_ps(lanes, p + i),
                                    _mm512_div_ps(_mm512_mul_ps(step, mi), d));
    _mm512_mask_storeu_ps(m + i, lanes, mi);
    _mm512_mask_storeu_ps(v + i, lanes, vi);
    _mm512_mask_storeu_ps(p + i, lanes, pi);
  }
}

bool same_bits(const torch::Tensor& a, const torch::Tensor& b) {
  return std::memcmp(a.data_ptr<float>(), b.data_ptr<float>(), a.numel() * sizeof(float)) == 0;
}

// The fused kernel that reproduces step_ops on this machine for n elements, if any: each form
// is tried for a few steps on random gradients spread over many orders of magnitude (a size
// with a vector tail, and the real one); nullopt keeps the ops (another CPU or LibTorch build).
std::optional<FlatAdam::Kernel> choose_kernel(int64_t n, const FlatAdamOptions& o) {
  if (!__builtin_cpu_supports("avx512f") || at::get_num_threads() != 1) return std::nullopt;
  auto gen = at::detail::createCPUGenerator(20261215);
  for (const bool m_fma : {true, false}) {
    for (const bool v_fma : {true, false}) {
      const FlatAdam::Kernel kernel{.m_fma = m_fma, .v_fma = v_fma};
      bool all = true;
      for (const int64_t size : {int64_t{2 * 32 + 31}, n}) {
        auto p = torch::randn({size}, gen), m = torch::zeros({size}), v = torch::zeros({size});
        auto p2 = p.clone(), m2 = m.clone(), v2 = v.clone();
        for (int64_t step = 1; step <= 4 && all; ++step) {
          const auto g = torch::randn({size}, gen) * torch::exp(torch::randn({size}, gen) * 3);
          {
            torch::NoGradGuard no_grad;
            step_ops(p, g, m, v, o, step);
          }
          step_fused(p2.data_ptr<float>(), g.data_ptr<float>(), m2.data_ptr<float>(),
                     v2.data_ptr<float>(), size, scalars(o, step), kernel);
          all = same_bits(p, p2) && same_bits(m, m2) && same_bits(v, v2);
        }
      }
      if (all) return kernel;
    }
  }
  return std::nullopt;
}

}  // namespace

FlatAdam::FlatAdam(FlatParameters& params, FlatAdamOptions options)
    : params_(params),
      options_(options),
      exp_avg_(torch::zeros_like(params.data())),
      exp_avg_sq_(torch::zeros_like(params.data())) {}

void FlatAdam::begin_step() {
  if (in_step_) throw std::logic_error("FlatAdam: begin_step() twice without end_step()");
  auto& p = params_.data();
  ++step_;
  if (!kernel_chosen_) {
    kernel_ = choose_kernel(p.numel(), options_);
    kernel_chosen_ = true;
  }
  fused_step_ = kernel_ && p.is_contiguous() && params_.grad().is_contiguous() &&
                exp_avg_.is_contiguous() && exp_avg_sq_.is_contiguous();
  done_.assign(static_cast<std::size_t>(p.size(0)), 0);
  in_step_ = true;
}

void FlatAdam::update_member(int64_t k) {
  if (!in_step_) throw std::logic_error("FlatAdam: update_member() outside a step");
  if (!fused_step_ || done_.at(static_cast<std::size_t>(k)) != 0) return;
  const int64_t n = params_.data().size(1);
  step_fused(params_.data().data_ptr<float>() + k * n, params_.grad().data_ptr<float>() + k * n,
             exp_avg_.data_ptr<float>() + k * n, exp_avg_sq_.data_ptr<float>() + k * n, n,
             scalars(options_, step_), *kernel_);
  done_[static_cast<std::size_t>(k)] = 1;
}

void FlatAdam::end_step() {
  if (!in_step_) throw std::logic_error("FlatAdam: end_step() without begin_step()");
  in_step_ = false;
  torch::NoGradGuard no_grad;
  auto& p = params_.data();
  if (!fused_step_) {
    step_ops(p, params_.grad(), exp_avg_, exp_avg_sq_, options_, step_);
    return;
  }
  const int64_t n = p.size(1);
  const AdamScalars s = scalars(options_, step_);
  for (int64_t k = 0; k < p.size(0); ++k) {  // runs of members not yet updated, in one pass each
    if (done_[static_cast<std::size_t>(k)] != 0) continue;
    int64_t end = k;
    while (end < p.size(0) && done_[static_cast<std::size_t>(end)] == 0) ++end;
    step_fused(p.data_ptr<float>() + k * n, params_.grad().data_ptr<float>() + k * n,
               exp_avg_.data_ptr<float>() + k * n, exp_avg_sq_.data_ptr<float>() + k * n,
               (end - k) * n, s, *kernel_);
    k = end;
  }
}

}  // namespace chdqn
