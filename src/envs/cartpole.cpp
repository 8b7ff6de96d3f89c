#include "envs/cartpole.h"

#include <cmath>

namespace chdqn {

CartPole::Obs CartPole::reset(Rng& rng) {
  for (double& v : state_) v = rng.uniform(kResetLow, kResetHigh);
  clock_.restart();
  return observation();
}

void CartPole::set_state(const State& state, int elapsed_steps) {
  check_finite_state(kSpec.id, state);
  state_ = state;
  clock_.restart(elapsed_steps);
}

CartPole::Obs CartPole::observation() const {
  return {static_cast<float>(state_[0]), static_cast<float>(state_[1]),
          static_cast<float>(state_[2]), static_cast<float>(state_[3])};
}

StepResult<4> CartPole::step(int action) {
  if (action < 0 || action >= kSpec.num_actions) {
    throw_bad_action(kSpec.id, action, kSpec.num_actions);
  }
  clock_.check_can_step(kSpec.id);
  auto [x, x_dot, theta, theta_dot] = state_;

  // Same expressions, same evaluation order as cartpole.py (np.square(v) is v * v).
  const double force = action == 1 ? kForceMag : -kForceMag;
  const double costheta = std::cos(theta);
  const double sintheta = std::sin(theta);
  const double temp = (force + kPoleMassLength * (theta_dot * theta_dot) * sintheta) / kTotalMass;
  const double thetaacc = (kGravity * sintheta - costheta * temp) /
                          (kLength * (4.0 / 3.0 - kMassPole * (costheta * costheta) / kTotalMass));
  const double xacc = temp - kPoleMassLength * thetaacc * costheta / kTotalMass;

  x = x + kTau * x_dot;
  x_dot = x_dot + kTau * xacc;
  theta = theta + kTau * theta_dot;
  theta_dot = theta_dot + kTau * thetaacc;
  state_ = {x, x_dot, theta, theta_dot};
  check_finite_state(kSpec.id, state_);

  const bool terminated =
      x < -kXThreshold || x > kXThreshold || theta < -kThetaThreshold || theta > kThetaThreshold;
  const bool truncated = clock_.tick(terminated, kSpec.max_episode_steps);
  return {observation(), 1.0, terminated, truncated};
}

}  // namespace chdqn
