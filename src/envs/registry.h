// The environments this project knows, by Gymnasium id, and a way to call a template on one.
//
//   visit_env("CartPole-v1", [&]<Environment E>() { ... });
//
// is how code that only has an id at run time (the config, the trajectory replayer) reaches
// the concrete class as a compile-time type.
#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include "envs/acrobot.h"
#include "envs/cartpole.h"
#include "envs/env.h"
#include "envs/mountain_car.h"

namespace chdqn {

inline constexpr std::array<std::string_view, 3> kEnvIds = {
    CartPole::kSpec.id, MountainCar::kSpec.id, Acrobot::kSpec.id};

// Throws std::invalid_argument naming the id and the known ids.
[[noreturn]] void throw_unknown_env(std::string_view id);

template <class F>
decltype(auto) visit_env(std::string_view id, F&& f) {
  if (id == CartPole::kSpec.id) return std::forward<F>(f).template operator()<CartPole>();
  if (id == MountainCar::kSpec.id) return std::forward<F>(f).template operator()<MountainCar>();
  if (id == Acrobot::kSpec.id) return std::forward<F>(f).template operator()<Acrobot>();
  throw_unknown_env(id);
}

// The spec of an environment by id (throws std::invalid_argument for an unknown id).
const EnvSpec& env_spec(std::string_view id);

}  // namespace chdqn
