#include "dqn/flat_adam.h"

#include <cmath>

#include <torch/torch.h>

namespace chdqn {

FlatAdam::FlatAdam(FlatParameters& params, FlatAdamOptions options)
    : params_(params),
      options_(options),
      exp_avg_(torch::zeros_like(params.data())),
      exp_avg_sq_(torch::zeros_like(params.data())) {}

void FlatAdam::step() {
  torch::NoGradGuard no_grad;
  auto& p = params_.data();
  const auto& grad = params_.grad();
  ++step_;
  // torch/csrc/api/src/optim/adam.cpp, Adam::step, line for line.
  const double bias_correction1 = 1 - std::pow(options_.beta1, static_cast<double>(step_));
  const double bias_correction2 = 1 - std::pow(options_.beta2, static_cast<double>(step_));
  exp_avg_.mul_(options_.beta1).add_(grad, 1 - options_.beta1);
  exp_avg_sq_.mul_(options_.beta2).addcmul_(grad, grad, 1 - options_.beta2);
  const auto denom = (exp_avg_sq_.sqrt() / std::sqrt(bias_correction2)).add_(options_.eps);
  const double step_size = options_.lr / bias_correction1;
  p.addcdiv_(exp_avg_, denom, -step_size);
}

}  // namespace chdqn
