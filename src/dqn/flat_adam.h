// FlatAdam: Adam (Kingma & Ba 2015) on a FlatParameters buffer, with exactly the arithmetic of
// torch::optim::Adam (LibTorch 1.13, no weight decay, no amsgrad) - the same ops in the same
// order, so it produces the same numbers (tests/test_dqn.cpp checks bit equality) - but as one
// handful of ops on the whole [K, P] buffer instead of a handful per parameter tensor.
//
// On an AVX-512 CPU with one LibTorch thread the step is one fused pass over the buffers that
// performs those ops' float operations element by element, used only after it has reproduced
// the ops' bits on random data of the buffer's size (first step; otherwise the ops).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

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
  // The fused pass's view of LibTorch's kernels (dqn/flat_adam.cpp): whether its build fused
  // the multiply-adds of the two moment updates.
  struct Kernel {
    bool m_fma = false;
    bool v_fma = false;
  };

  FlatAdam(FlatParameters& params, FlatAdamOptions options);
  // One step of every member.
  void step() {
    begin_step();
    end_step();
  }
  // The same step taken member by member, each as soon as its gradient is complete (while it is
  // in cache): begin_step(), update_member(k) for any members (each at most once), end_step()
  // for the rest. The same numbers as step(): the update is elementwise, and update_member does
  // nothing unless the fused pass runs (the ops then update every member in end_step()).
  void begin_step();
  void update_member(int64_t k);
  void end_step();
  // Leaves a step that cannot finish (the gradient pass threw): the members updated so far keep
  // their update, the others are left as they are, and the next begin_step() is allowed. The
  // caller reports the failure; the optimizer's state is no longer one of whole steps.
  void cancel_step() noexcept { in_step_ = false; }

  int64_t steps() const { return step_; }
  torch::Tensor& exp_avg() { return exp_avg_; }        // [K, P]
  torch::Tensor& exp_avg_sq() { return exp_avg_sq_; }  // [K, P]
  void set_steps(int64_t steps) { step_ = steps; }
  bool fused() const { return kernel_.has_value(); }  // after the first step()

 private:
  FlatParameters& params_;
  FlatAdamOptions options_;
  std::optional<Kernel> kernel_;
  bool kernel_chosen_ = false;
  bool fused_step_ = false;    // this step runs the fused pass (kernel_ and flat buffers)
  std::vector<uint8_t> done_;  // [K]: members this step has updated
  bool in_step_ = false;
  torch::Tensor exp_avg_;
  torch::Tensor exp_avg_sq_;
  int64_t step_ = 0;
};

}  // namespace chdqn
