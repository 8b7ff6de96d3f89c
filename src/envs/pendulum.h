// Pendulum-v1: swing a pendulum up from a random angle and keep it upright with a limited torque.
//
// Port of Gymnasium 1.4.0 `gymnasium/envs/classic_control/pendulum.py` with `gymnasium.make`'s
// TimeLimit(200). The state is (theta, theta_dot) in float64, theta = 0 upright and never
// wrapped. One step, in the source's order: clip the torque to [-2, 2]; the reward is minus the
// cost of the state *before* the step, angle_normalize(th)**2 + 0.1*thdot**2 + 0.001*u**2; then
// semi-implicit Euler: thdot += (15 sin(th) + 3u) * 0.05, clipped to [-8, 8], and th += thdot *
// 0.05 with the new velocity. It never terminates; truncated at 200 steps. Reset: theta
// U[-pi, pi), theta_dot U[-1, 1), float64. Observation: float32 [cos th, sin th, thdot].
//
// Details that decide bit-exactness (tests/data/gymnasium/README.md, "Pendulum-v1"):
//   * angle_normalize is Python's floored modulo ((x + pi) % 2pi) - pi, not fmod and not a loop;
//   * the two squares of the state are Python `**`, libm pow(x, 2.0) (python_square in env.h);
//   * after the clip every use of the torque is in float64 (numpy 1.x promotion).
//
// Gymnasium's action is a continuous torque (`step_torque`). For DQN the env is built with a
// list of torque levels, and `step(a)` applies level a: by default five, -2, -1, 0, 1, 2.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "envs/env.h"

namespace chdqn {

class Pendulum {
 public:
  using State = std::array<double, 2>;  // theta (0 = upright, never wrapped), theta_dot
  using Obs = std::array<float, 3>;     // float32 [cos theta, sin theta, theta_dot]

  static constexpr double kMaxSpeed = 8;  // an integer in the source
  static constexpr double kMaxTorque = 2.0;
  static constexpr double kDt = 0.05;
  static constexpr double kGravity = 10.0;  // `g`, the constructor's default
  static constexpr double kMass = 1.0;
  static constexpr double kLength = 1.0;
  static constexpr double kPi = 3.141592653589793;
  static constexpr double kResetThetaHigh = kPi;     // DEFAULT_X: theta ~ U[-pi, pi)
  static constexpr double kResetThetaDotHigh = 1.0;  // DEFAULT_Y: theta_dot ~ U[-1, 1)
  static constexpr std::array<double, 5> kDefaultTorqueLevels = {-2.0, -1.0, 0.0, 1.0, 2.0};

  static constexpr std::array<float, 3> kObsHigh = {1.0F, 1.0F, static_cast<float>(kMaxSpeed)};
  static constexpr std::array<float, 3> kObsLow = {-1.0F, -1.0F, -kObsHigh[2]};
  static constexpr EnvSpec kSpec{.id = "Pendulum-v1",
                                 .obs_dim = 3,
                                 // The default number of torque levels; an env built with
                                 // another list reports its own count in num_actions().
                                 .num_actions = static_cast<int>(kDefaultTorqueLevels.size()),
                                 .max_episode_steps = 200,
                                 .obs_low = kObsLow,
                                 .obs_high = kObsHigh,
                                 // Gymnasium registers no reward_threshold for Pendulum-v1;
                                 // -200 is a commonly used "solved" level, provisional until
                                 // docs/protocol.md states the project's threshold.
                                 .reward_threshold = -200.0,
                                 .short_name = "pendulum"};

  // Exact bounds: cos and sin are in [-1, 1] and the dynamics clip theta_dot to +-8, so no
  // observation after a reset or a step ever leaves them (tested).
  static constexpr std::array<double, 3> kNormalizerLow = {-1.0, -1.0, -kMaxSpeed};
  static constexpr std::array<double, 3> kNormalizerHigh = {1.0, 1.0, kMaxSpeed};

  // The discrete actions: torque level i is action i. At least 2 levels, each finite and in
  // [-2, 2], no two equal; otherwise throws std::invalid_argument saying which rule is broken.
  Pendulum();  // kDefaultTorqueLevels
  explicit Pendulum(std::vector<double> torque_levels);

  Obs reset(Rng& rng);
  // Applies torque level `action` (std::out_of_range outside [0, num_actions())).
  StepResult<3> step(int action);
  // Gymnasium's step(np.array([u])): any finite torque, clipped to [-2, 2] by the env; a
  // non-finite torque throws std::invalid_argument.
  StepResult<3> step_torque(double u);
  // Any finite state (theta unbounded, theta_dot even beyond +-8, as Gymnasium allows).
  void set_state(const State& state, int elapsed_steps = 0);

  const State& state() const { return state_; }
  int elapsed_steps() const { return clock_.elapsed(); }
  bool episode_over() const { return clock_.over(); }
  Obs observation() const;
  int num_actions() const { return static_cast<int>(torque_levels_.size()); }
  const std::vector<double>& torque_levels() const { return torque_levels_; }

 private:
  std::vector<double> torque_levels_;
  State state_{};
  EpisodeClock clock_;
};

// Throws std::invalid_argument unless `levels` is a valid list of torque levels (see the
// constructor); the config layer calls it to reject a bad list before a run starts.
void check_torque_levels(std::span<const double> levels);

// pendulum.py `angle_normalize`: ((x + pi) % (2 pi)) - pi with Python's floored modulo, so the
// result is in [-pi, pi) (angle_normalize(pi) = -pi). Exposed for tests.
double pendulum_angle_normalize(double x);

}  // namespace chdqn
