// MountainCar-v0: an under-powered car in a valley must rock back and forth to reach the flag.
//
// Port of Gymnasium 1.4.0 `gymnasium/envs/classic_control/mountain_car.py` (Moore 1990) with
// `gymnasium.make`'s TimeLimit(200). Reward -1 on every step, including the terminating one;
// terminated when position >= 0.5 and velocity >= 0. Reset: position U[-0.6, -0.4), velocity 0.
// Bit-exact with Gymnasium on tests/data/gymnasium/.
#pragma once

#include <array>

#include "envs/env.h"

namespace chdqn {

class MountainCar {
 public:
  using State = std::array<double, 2>;  // position, velocity
  using Obs = std::array<float, 2>;

  static constexpr double kMinPosition = -1.2;
  static constexpr double kMaxPosition = 0.6;
  static constexpr double kMaxSpeed = 0.07;
  static constexpr double kGoalPosition = 0.5;
  static constexpr double kGoalVelocity = 0.0;
  static constexpr double kForce = 0.001;
  static constexpr double kGravity = 0.0025;
  static constexpr double kResetLow = -0.6;
  static constexpr double kResetHigh = -0.4;

  static constexpr std::array<float, 2> kObsLow = {static_cast<float>(kMinPosition),
                                                   static_cast<float>(-kMaxSpeed)};
  static constexpr std::array<float, 2> kObsHigh = {static_cast<float>(kMaxPosition),
                                                    static_cast<float>(kMaxSpeed)};
  static constexpr EnvSpec kSpec{.id = "MountainCar-v0",
                                 .obs_dim = 2,
                                 .num_actions = 3,
                                 .max_episode_steps = 200,
                                 .obs_low = kObsLow,
                                 .obs_high = kObsHigh,
                                 .reward_threshold = -110.0,
                                 .short_name = "mountaincar"};

  // Default input-normaliser bounds: Gymnasium's exact observation bounds (the dynamics clip
  // position and velocity to them), in float64.
  static constexpr std::array<double, 2> kNormalizerLow = {kMinPosition, -kMaxSpeed};
  static constexpr std::array<double, 2> kNormalizerHigh = {kMaxPosition, kMaxSpeed};

  Obs reset(Rng& rng);
  StepResult<2> step(int action);
  void set_state(const State& state, int elapsed_steps = 0);

  const State& state() const { return state_; }
  int elapsed_steps() const { return clock_.elapsed(); }
  bool episode_over() const { return clock_.over(); }
  Obs observation() const;
  int num_actions() const { return kSpec.num_actions; }

  // Height of the track at the car, Gymnasium's `_height`: sin(3 * position) * 0.45 + 0.55.
  double height() const;

 private:
  State state_{};
  EpisodeClock clock_;
};

}  // namespace chdqn
