// Acrobot-v1: a two-link pendulum actuated at the middle joint; swing the tip above the bar.
//
// Port of Gymnasium 1.4.0 `gymnasium/envs/classic_control/acrobot.py` (Sutton 1996; "book"
// dynamics of Sutton & Barto 2018, as Gymnasium's default) with `gymnasium.make`'s
// TimeLimit(500). One RK4 step of dt = 0.2 with the torque carried as a fifth state component,
// then both angles wrapped into [-pi, pi], then velocities clipped to +-4pi / +-9pi; terminated
// when -cos(theta1) - cos(theta2 + theta1) > 1 (reward 0 on that step, else -1). Reset: four iid
// U[-0.1, 0.1) cast to float32. Observation: float32 [cos t1, sin t1, cos t2, sin t2, dt1, dt2].
//
// Two float details decide bit-exactness (see tests/data/gymnasium/README.md):
//   * Python's `x**2` is libm pow(x, 2.0), which is not always x*x;
//   * right after reset() Gymnasium's state is a float32 array, so the reset observation's
//     cos/sin are numpy's float32 kernels, not float64 libm; after any step the state is float64.
#pragma once

#include <array>

#include "envs/env.h"

namespace chdqn {

class Acrobot {
 public:
  using State = std::array<double, 4>;  // theta1, theta2 (relative to link 1), dtheta1, dtheta2
  using Obs = std::array<float, 6>;

  static constexpr double kPi = 3.141592653589793;
  static constexpr double kDt = 0.2;
  static constexpr double kLinkLength1 = 1.0;
  static constexpr double kLinkMass1 = 1.0;
  static constexpr double kLinkMass2 = 1.0;
  static constexpr double kLinkComPos1 = 0.5;
  static constexpr double kLinkComPos2 = 0.5;
  static constexpr double kLinkMoi = 1.0;
  static constexpr double kMaxVel1 = 4 * kPi;
  static constexpr double kMaxVel2 = 9 * kPi;
  static constexpr double kGravity = 9.8;
  static constexpr std::array<double, 3> kAvailTorque = {-1.0, 0.0, 1.0};
  static constexpr double kResetLow = -0.1;
  static constexpr double kResetHigh = 0.1;

  static constexpr std::array<float, 6> kObsHigh = {
      1.0F, 1.0F, 1.0F, 1.0F, static_cast<float>(kMaxVel1), static_cast<float>(kMaxVel2)};
  static constexpr std::array<float, 6> kObsLow = {-1.0F, -1.0F,        -1.0F,
                                                   -1.0F, -kObsHigh[4], -kObsHigh[5]};
  static constexpr EnvSpec kSpec{.id = "Acrobot-v1",
                                 .obs_dim = 6,
                                 .num_actions = 3,
                                 .max_episode_steps = 500,
                                 .obs_low = kObsLow,
                                 .obs_high = kObsHigh,
                                 .reward_threshold = -100.0,
                                 .short_name = "acrobot"};

  // Default input-normaliser bounds, exact: cos and sin in [-1, 1], the velocities clipped to
  // +-4pi and +-9pi by the dynamics.
  static constexpr std::array<double, 6> kNormalizerLow = {-1.0, -1.0,      -1.0,
                                                           -1.0, -kMaxVel1, -kMaxVel2};
  static constexpr std::array<double, 6> kNormalizerHigh = {1.0, 1.0, 1.0, 1.0, kMaxVel1, kMaxVel2};

  Obs reset(Rng& rng);
  StepResult<6> step(int action);
  // At elapsed_steps == 0 a state whose four values are float32-representable is treated as
  // Gymnasium's reset() leaves it (a float32 array); otherwise the state is float64.
  void set_state(const State& state, int elapsed_steps = 0);

  const State& state() const { return state_; }
  int elapsed_steps() const { return clock_.elapsed(); }
  bool episode_over() const { return clock_.over(); }
  Obs observation() const;
  int num_actions() const { return kSpec.num_actions; }

  // Height of the tip above the pivot, -cos(theta1) - cos(theta2 + theta1), in [-2, 2].
  double height() const;

 private:
  State state_{};
  bool float32_state_ = false;  // true between reset() and the first step
  EpisodeClock clock_;
};

// numpy 1.24's float32 sin/cos kernels (Cody-Waite reduction + minimax polynomials with fused
// multiply-adds, `loops_trigonometric.dispatch.c.src`), which differ from libm's sinf/cosf in
// the last bit for some inputs. Exposed for tests.
float numpy_sinf(float x);
float numpy_cosf(float x);

}  // namespace chdqn
