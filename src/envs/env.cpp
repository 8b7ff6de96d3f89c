#include "envs/env.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace chdqn {

double python_square(double x) {
  // GCC folds std::pow(x, 2.0) into x*x; calling through a volatile pointer keeps the libm call.
  static double (*volatile const pow_fn)(double, double) = &::pow;
  return pow_fn(x, 2.0);
}

void throw_bad_action(std::string_view env_id, int action, int num_actions) {
  throw std::out_of_range(
      fmt::format("{}: action {} is outside [0, {})", env_id, action, num_actions));
}

void throw_episode_over(std::string_view env_id, int elapsed, bool terminated) {
  throw std::logic_error(fmt::format(
      "{}: step() called after the episode ended ({} at elapsed step {}); call reset() first",
      env_id, terminated ? "terminated" : "truncated", elapsed));
}

void throw_non_finite_state(std::string_view env_id, std::span<const double> state) {
  throw std::invalid_argument(
      fmt::format("{}: non-finite state [{}]", env_id, fmt::join(state, ", ")));
}

void check_finite_state(std::string_view env_id, std::span<const double> state) {
  for (const double v : state) {
    if (!std::isfinite(v)) throw_non_finite_state(env_id, state);
  }
}

}  // namespace chdqn
