#include "nets/batched_linear.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <torch/torch.h>

namespace chdqn {

BatchedLinearImpl::BatchedLinearImpl(BatchedLinearOptions options_) : options(std::move(options_)) {
  reset();
}

void BatchedLinearImpl::reset() {
  const int64_t k = options.population();
  if (options.in() <= 0 || options.out() <= 0 || k <= 0) {
    throw std::invalid_argument(
        fmt::format("BatchedLinear: need in, out, population > 0, got {}, {}, {}", options.in(),
                    options.out(), k));
  }
  weight = register_parameter("weight", torch::empty({k, options.in(), options.out()}));
  bias = register_parameter("bias", torch::empty({k, 1, options.out()}));
  // LibTorch's Linear::reset_parameters: kaiming_uniform_(a = sqrt(5)) is U(-1/sqrt(in), ..).
  const double bound = 1.0 / std::sqrt(static_cast<double>(options.in()));
  torch::NoGradGuard no_grad;
  weight.uniform_(-bound, bound);
  bias.uniform_(-bound, bound);
}

void BatchedLinearImpl::initialize(std::span<torch::Generator> generators) {
  if (static_cast<int64_t>(generators.size()) != options.population()) {
    throw std::invalid_argument("BatchedLinear::initialize: one generator per member");
  }
  const double bound = 1.0 / std::sqrt(static_cast<double>(options.in()));
  torch::NoGradGuard no_grad;
  for (int64_t m = 0; m < options.population(); ++m) {
    weight[m].uniform_(-bound, bound, generators[m]);
    bias[m].uniform_(-bound, bound, generators[m]);
  }
}

torch::Tensor BatchedLinearImpl::forward(const torch::Tensor& x) {
  return torch::baddbmm(bias, x, weight);
}

}  // namespace chdqn
