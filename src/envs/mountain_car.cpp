#include "envs/mountain_car.h"

#include <algorithm>
#include <cmath>

namespace chdqn {

MountainCar::Obs MountainCar::reset(Rng& rng) {
  state_ = {rng.uniform(kResetLow, kResetHigh), 0.0};
  clock_.restart();
  return observation();
}

void MountainCar::set_state(const State& state, int elapsed_steps) {
  check_finite_state(kSpec.id, state);
  state_ = state;
  clock_.restart(elapsed_steps);
}

MountainCar::Obs MountainCar::observation() const {
  return {static_cast<float>(state_[0]), static_cast<float>(state_[1])};
}

double MountainCar::height() const { return std::sin(3 * state_[0]) * 0.45 + 0.55; }

StepResult<2> MountainCar::step(int action) {
  if (action < 0 || action >= kSpec.num_actions) {
    throw_bad_action(kSpec.id, action, kSpec.num_actions);
  }
  clock_.check_can_step(kSpec.id);
  auto [position, velocity] = state_;

  // mountain_car.py: the increment is summed first, then added; np.clip is min(max()).
  velocity += (action - 1) * kForce + std::cos(3 * position) * (-kGravity);
  velocity = std::min(std::max(velocity, -kMaxSpeed), kMaxSpeed);
  position += velocity;
  position = std::min(std::max(position, kMinPosition), kMaxPosition);
  if (position == kMinPosition && velocity < 0) velocity = 0;
  state_ = {position, velocity};

  const bool terminated = position >= kGoalPosition && velocity >= kGoalVelocity;
  const bool truncated = clock_.tick(terminated, kSpec.max_episode_steps);
  return {observation(), -1.0, terminated, truncated};
}

}  // namespace chdqn
