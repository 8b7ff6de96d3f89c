#include "envs/pendulum.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace chdqn {

double pendulum_angle_normalize(double x) {
  // ((x + np.pi) % (2 * np.pi)) - np.pi: numpy's float64 remainder is floored (the sign of the
  // divisor), a zero remainder is +0.0.
  constexpr double two_pi = 2 * Pendulum::kPi;
  double m = std::fmod(x + Pendulum::kPi, two_pi);
  if (m != 0) {
    if (m < 0) m += two_pi;
  } else {
    m = 0.0;
  }
  return m - Pendulum::kPi;
}

void check_torque_levels(std::span<const double> levels) {
  const std::string_view id = Pendulum::kSpec.id;
  if (levels.size() < 2) {
    throw std::invalid_argument(fmt::format("{}: torque levels need at least 2 values (got [{}])",
                                            id, fmt::join(levels, ", ")));
  }
  for (std::size_t i = 0; i < levels.size(); ++i) {
    const double v = levels[i];
    if (!std::isfinite(v)) {
      throw std::invalid_argument(
          fmt::format("{}: torque level {} is {}, not a finite number", id, i, v));
    }
    if (v < -Pendulum::kMaxTorque || v > Pendulum::kMaxTorque) {
      throw std::invalid_argument(
          fmt::format("{}: torque level {} is {}, outside [-{}, {}] (the env would clip it to {})",
                      id, i, v, Pendulum::kMaxTorque, Pendulum::kMaxTorque,
                      std::clamp(v, -Pendulum::kMaxTorque, Pendulum::kMaxTorque)));
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (levels[j] == v) {
        throw std::invalid_argument(
            fmt::format("{}: torque levels {} and {} are both {} (two actions would do the same)",
                        id, j, i, v));
      }
    }
  }
}

Pendulum::Pendulum() : Pendulum({kDefaultTorqueLevels.begin(), kDefaultTorqueLevels.end()}) {}

Pendulum::Pendulum(std::vector<double> torque_levels) : torque_levels_(std::move(torque_levels)) {
  check_torque_levels(torque_levels_);
}

Pendulum::Obs Pendulum::reset(Rng& rng) {
  // np_random.uniform(low=-high, high=high), high = [pi, 1.0]: theta first.
  const double theta = rng.uniform(-kResetThetaHigh, kResetThetaHigh);
  const double theta_dot = rng.uniform(-kResetThetaDotHigh, kResetThetaDotHigh);
  state_ = {theta, theta_dot};
  clock_.restart();
  return observation();
}

void Pendulum::set_state(const State& state, int elapsed_steps) {
  check_finite_state(kSpec.id, state);
  state_ = state;
  clock_.restart(elapsed_steps);
}

Pendulum::Obs Pendulum::observation() const {
  const auto [theta, theta_dot] = state_;
  return {static_cast<float>(std::cos(theta)), static_cast<float>(std::sin(theta)),
          static_cast<float>(theta_dot)};
}

StepResult<3> Pendulum::step(int action) {
  if (action < 0 || action >= num_actions()) throw_bad_action(kSpec.id, action, num_actions());
  return step_torque(torque_levels_[static_cast<std::size_t>(action)]);
}

StepResult<3> Pendulum::step_torque(double torque) {
  if (!std::isfinite(torque)) {
    throw std::invalid_argument(fmt::format("{}: torque {} is not finite", kSpec.id, torque));
  }
  clock_.check_can_step(kSpec.id);
  const auto [th, thdot] = state_;

  // pendulum.py `step`, same expressions, same order. np.clip is min(max()).
  constexpr double g = kGravity;
  constexpr double m = kMass;
  constexpr double l = kLength;
  constexpr double dt = kDt;
  const double u = std::min(std::max(torque, -kMaxTorque), kMaxTorque);
  const double costs =
      python_square(pendulum_angle_normalize(th)) + 0.1 * python_square(thdot) + 0.001 * (u * u);

  double newthdot = thdot + (3 * g / (2 * l) * std::sin(th) + 3.0 / (m * (l * l)) * u) * dt;
  newthdot = std::min(std::max(newthdot, -kMaxSpeed), kMaxSpeed);
  const double newth = th + newthdot * dt;
  state_ = {newth, newthdot};
  check_finite_state(kSpec.id, state_);

  const bool truncated = clock_.tick(false, kSpec.max_episode_steps);
  return {observation(), -costs, false, truncated};
}

}  // namespace chdqn
