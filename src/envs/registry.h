// The environments this project knows, by Gymnasium id, and a way to call a template on one.
//
//   visit_env("CartPole-v1", [&]<Environment E>() { ... });
//
// is how code that only has an id at run time (the config, the trajectory replayer) reaches
// the concrete class as a compile-time type. kEnvNames is the one table of environment names:
// the Gymnasium id and the short name used in run folders and sweep labels.
#pragma once

#include <array>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include "envs/acrobot.h"
#include "envs/cartpole.h"
#include "envs/env.h"
#include "envs/mountain_car.h"
#include "envs/pendulum.h"

namespace chdqn {

struct EnvName {
  std::string_view id;          // Gymnasium id, the class's kSpec.id
  std::string_view short_name;  // run folders ({env} in run_name), sweep labels
};

inline constexpr std::array<EnvName, 4> kEnvNames = {{
    {CartPole::kSpec.id, "cartpole"},
    {MountainCar::kSpec.id, "mountaincar"},
    {Acrobot::kSpec.id, "acrobot"},
    {Pendulum::kSpec.id, "pendulum"},
}};

inline constexpr std::array<std::string_view, kEnvNames.size()> kEnvIds = [] {
  std::array<std::string_view, kEnvNames.size()> ids;
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = kEnvNames[i].id;
  return ids;
}();

// Throws std::invalid_argument naming the id and the known ids.
[[noreturn]] void throw_unknown_env(std::string_view id);

// Calls f.template operator()<E>() for the class E whose kSpec.id is `id` (every id of
// kEnvNames; tested); throws std::invalid_argument for an unknown id.
template <class F>
decltype(auto) visit_env(std::string_view id, F&& f) {
  if (id == CartPole::kSpec.id) return std::forward<F>(f).template operator()<CartPole>();
  if (id == MountainCar::kSpec.id) return std::forward<F>(f).template operator()<MountainCar>();
  if (id == Acrobot::kSpec.id) return std::forward<F>(f).template operator()<Acrobot>();
  if (id == Pendulum::kSpec.id) return std::forward<F>(f).template operator()<Pendulum>();
  throw_unknown_env(id);
}

// The spec of an environment by id (throws std::invalid_argument for an unknown id).
const EnvSpec& env_spec(std::string_view id);

// "CartPole-v1" -> "cartpole" and back; both throw std::invalid_argument for a name that is not
// in kEnvNames, listing the known ones.
std::string_view short_env_name(std::string_view id);
std::string_view env_id_from_short(std::string_view short_name);

// An environment's default input-normaliser bounds, its class's kNormalizerLow/High
// (obs_dim values each; docs/networks.md says why each is what it is).
struct NormalizerBounds {
  std::span<const double> low;
  std::span<const double> high;
};
NormalizerBounds default_normalizer_bounds(std::string_view id);

}  // namespace chdqn
