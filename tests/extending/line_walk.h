// LineWalk-v0: a walk on a line, docs/extending.md's worked example ("Adding an environment").
// The position starts at U[-0.5, 0.5]; action 0 steps -0.5, action 1 steps +0.5;
// the reward is -1 per step; the episode terminates past +5 and is truncated after 100 steps.
#pragma once

#include <array>

#include "envs/env.h"

namespace chdqn {

class LineWalk {
 public:
  using State = std::array<double, 1>;  // the position
  using Obs = std::array<float, 1>;

  static constexpr double kGoal = 5.0;
  static constexpr std::array<float, 1> kObsHigh = {10.0F};
  static constexpr std::array<float, 1> kObsLow = {-10.0F};
  static constexpr EnvSpec kSpec{.id = "LineWalk-v0",
                                 .obs_dim = 1,
                                 .num_actions = 2,
                                 .max_episode_steps = 100,
                                 .obs_low = kObsLow,
                                 .obs_high = kObsHigh,
                                 .reward_threshold = -20.0,
                                 .short_name = "linewalk"};
  // The input normaliser's default bounds (docs/networks.md).
  static constexpr std::array<double, 1> kNormalizerLow = {-10.0};
  static constexpr std::array<double, 1> kNormalizerHigh = {10.0};

  Obs reset(Rng& rng);
  StepResult<1> step(int action);
  void set_state(const State& s, int elapsed = 0) {
    state_ = s;
    clock_.restart(elapsed);
  }
  const State& state() const { return state_; }
  int elapsed_steps() const { return clock_.elapsed(); }
  bool episode_over() const { return clock_.over(); }
  Obs observation() const { return {static_cast<float>(state_[0])}; }
  int num_actions() const { return kSpec.num_actions; }

 private:
  State state_{};
  EpisodeClock clock_;
};

}  // namespace chdqn
