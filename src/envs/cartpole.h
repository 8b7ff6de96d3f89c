// CartPole-v1: a pole on a cart; push left or right to keep it upright.
//
// Port of Gymnasium 1.4.0 `gymnasium/envs/classic_control/cartpole.py` (Barto, Sutton &
// Anderson 1983) with `gymnasium.make`'s TimeLimit(500). Explicit Euler (positions advance
// with the old velocities); reward +1 on every step, including the terminating one; terminated
// when |x| > 2.4 or |theta| > 12 degrees (strict, on the float64 state). Reset: the four state
// components iid U[-0.05, 0.05). Bit-exact with Gymnasium on tests/data/gymnasium/.
#pragma once

#include <array>
#include <limits>

#include "envs/env.h"

namespace chdqn {

class CartPole {
 public:
  using State = std::array<double, 4>;  // x, x_dot, theta, theta_dot
  using Obs = std::array<float, 4>;     // float32 of the state

  static constexpr double kGravity = 9.8;
  static constexpr double kMassCart = 1.0;
  static constexpr double kMassPole = 0.1;
  static constexpr double kTotalMass = kMassPole + kMassCart;
  static constexpr double kLength = 0.5;  // half the pole's length
  static constexpr double kPoleMassLength = kMassPole * kLength;
  static constexpr double kForceMag = 10.0;
  static constexpr double kTau = 0.02;  // seconds per step
  static constexpr double kPi = 3.141592653589793;
  static constexpr double kThetaThreshold = 12 * 2 * kPi / 360;  // radians
  static constexpr double kXThreshold = 2.4;
  static constexpr double kResetLow = -0.05;
  static constexpr double kResetHigh = 0.05;

  static constexpr float kInf = std::numeric_limits<float>::infinity();
  static constexpr std::array<float, 4> kObsHigh = {static_cast<float>(kXThreshold * 2), kInf,
                                                    static_cast<float>(kThetaThreshold * 2), kInf};
  static constexpr std::array<float, 4> kObsLow = {-kObsHigh[0], -kInf, -kObsHigh[2], -kInf};
  static constexpr EnvSpec kSpec{.id = "CartPole-v1",
                                 .obs_dim = 4,
                                 .num_actions = 2,
                                 .max_episode_steps = 500,
                                 .obs_low = kObsLow,
                                 .obs_high = kObsHigh,
                                 .reward_threshold = 475.0,
                                 .short_name = "cartpole"};

  // Default input-normaliser bounds (docs/networks.md). x and theta: the termination
  // thresholds, which the state passes by at most one step before the episode ends. The
  // velocities are unbounded in Gymnasium: chosen scales (the Python reference's in
  // ../shared/bench), clamped beyond; max |x_dot| = 1.92 and max |theta_dot| = 3.07 in the
  // recorded Gymnasium trajectories.
  static constexpr std::array<double, 4> kNormalizerLow = {-kXThreshold, -3.0, -kThetaThreshold,
                                                           -3.5};
  static constexpr std::array<double, 4> kNormalizerHigh = {kXThreshold, 3.0, kThetaThreshold, 3.5};

  Obs reset(Rng& rng);
  StepResult<4> step(int action);
  void set_state(const State& state, int elapsed_steps = 0);

  const State& state() const { return state_; }
  int elapsed_steps() const { return clock_.elapsed(); }
  bool episode_over() const { return clock_.over(); }
  Obs observation() const;
  int num_actions() const { return kSpec.num_actions; }

 private:
  State state_{};
  EpisodeClock clock_;
};

}  // namespace chdqn
