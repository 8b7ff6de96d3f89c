#include "nets/flat_parameters.h"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>
#include <torch/torch.h>

namespace chdqn {

FlatParameters::FlatParameters(torch::nn::Module& module, int64_t population, bool with_grad) {
  auto params = module.parameters();
  int64_t per_member = 0;
  for (const auto& p : params) {
    if (p.dim() < 1 || p.size(0) != population) {
      throw std::invalid_argument(
          fmt::format("FlatParameters: a parameter of {} dims and leading size {} has no "
                      "leading population dimension {}",
                      p.dim(), p.dim() > 0 ? p.size(0) : 0, population));
    }
    per_member += p.numel() / population;
  }
  torch::NoGradGuard no_grad;
  data_ = torch::empty({population, per_member});
  if (with_grad) grad_ = torch::zeros({population, per_member});
  int64_t offset = 0;
  for (auto& p : params) {
    const int64_t n = p.numel() / population;
    auto view = data_.narrow(1, offset, n).view(p.sizes());
    view.copy_(p.detach());
    p.set_data(view);
    if (with_grad) p.mutable_grad() = grad_.narrow(1, offset, n).view(p.sizes());
    offset += n;
  }
}

void FlatParameters::zero_grad(int64_t k) {
  if (k < 0 || k >= grad_.size(0)) {
    throw std::out_of_range(
        fmt::format("FlatParameters::zero_grad: member {} of {}", k, grad_.size(0)));
  }
  const int64_t p = grad_.size(1);
  std::fill_n(grad_.data_ptr<float>() + k * p, p, 0.0F);
}

}  // namespace chdqn
