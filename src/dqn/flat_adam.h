// FlatAdam: Adam (Kingma & Ba 2015) on a FlatParameters buffer, with exactly the arithmetic of
// torch::optim::Adam (LibTorch 1.13, no weight decay, no amsgrad) - the same ops in the same
// order, so it produces the same numbers (tests/test_dqn.cpp checks bit equality) - but as one
// handful of ops on the whole [K, P] buffer instead of a handful per parameter tensor.
#pragma once

#include <cstdint>

#include <torch/types.h>

#include "nets/flat_parameters.h"

namespace chdqn {

struct FlatAdamOptions {
  double lr = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
};

class FlatAdam {
 public:
  FlatAdam(FlatParameters& params, FlatAdamOptions options);
  void step();

  int64_t steps() const { return step_; }
  torch::Tensor& exp_avg() { return exp_avg_; }        // [K, P]
  torch::Tensor& exp_avg_sq() { return exp_avg_sq_; }  // [K, P]
  void set_steps(int64_t steps) { step_ = steps; }

 private:
  FlatParameters& params_;
  FlatAdamOptions options_;
  torch::Tensor exp_avg_;
  torch::Tensor exp_avg_sq_;
  int64_t step_ = 0;
};

}  // namespace chdqn
