// The environments this project knows, by Gymnasium id, and a way to call a template on one.
//
//   visit_env("CartPole-v1", [&]<Environment E>() { ... });
//
// is how code that only has an id at run time (the config, the trajectory replayer) reaches
// the concrete class as a compile-time type. RegisteredEnvs is the one list of environments;
// kEnvNames (the Gymnasium id and the short name used in run folders and sweep labels, both
// from each class's kSpec) and kEnvIds derive from it.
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
  std::string_view short_name;  // run folders ({env} in run_name), sweep labels: kSpec.short_name
};

template <class... E>
struct EnvList {};

// The registered environments, one entry each (docs/extending.md, "Adding an environment"); the
// order is the docs' and the reports'. Everything that lists environments derives from it.
using RegisteredEnvs = EnvList<CartPole, MountainCar, Acrobot, Pendulum>;

namespace detail {
template <class... E>
constexpr auto env_names(EnvList<E...>) {
  return std::array<EnvName, sizeof...(E)>{{{E::kSpec.id, E::kSpec.short_name}...}};
}
}  // namespace detail

inline constexpr auto kEnvNames = detail::env_names(RegisteredEnvs{});

inline constexpr std::array<std::string_view, kEnvNames.size()> kEnvIds = [] {
  std::array<std::string_view, kEnvNames.size()> ids;
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = kEnvNames[i].id;
  return ids;
}();

// Throws std::invalid_argument naming the id and the known ids.
[[noreturn]] void throw_unknown_env(std::string_view id);

namespace detail {
template <class F, class First, class... Rest>
decltype(auto) visit_env(std::string_view id, F&& f) {
  if (id == First::kSpec.id) return std::forward<F>(f).template operator()<First>();
  if constexpr (sizeof...(Rest) > 0) {
    return visit_env<F, Rest...>(id, std::forward<F>(f));
  } else {
    throw_unknown_env(id);
  }
}
template <class F, class... E>
decltype(auto) visit_env_of(EnvList<E...>, std::string_view id, F&& f) {
  return visit_env<F, E...>(id, std::forward<F>(f));
}
}  // namespace detail

// Calls f.template operator()<E>() for the registered class E whose kSpec.id is `id`; throws
// std::invalid_argument for an unknown id.
template <class F>
decltype(auto) visit_env(std::string_view id, F&& f) {
  return detail::visit_env_of(RegisteredEnvs{}, id, std::forward<F>(f));
}

// Calls f.template operator()<E>() for every registered E, in order.
template <class F>
void for_each_env(F&& f) {
  [&]<class... E>(EnvList<E...>) { (f.template operator()<E>(), ...); }(RegisteredEnvs{});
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
