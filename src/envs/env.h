// The environment contract: a spec (data), `reset(rng)`, `step(action)`, and state access.
//
// Environments are small concrete classes (cartpole.h, mountain_car.h, acrobot.h, pendulum.h),
// each a line-for-line port of Gymnasium's classic-control source, checked bit-exactly against
// trajectories recorded from Gymnasium (tests/data/gymnasium/). The trainer is a template over
// the `Environment` concept below; there is no virtual base class. Every env class also holds
// its default input-normaliser bounds as data (kNormalizerLow/High, docs/networks.md).
//
// Semantics shared by every environment (Gymnasium's, with the TimeLimit wrapper applied):
//   * the internal state is float64; the observation is float32 of it, computed after the step;
//   * `terminated` is decided on the float64 state; `truncated` is `elapsed >= max_episode_steps`,
//     independent of `terminated` (both can be true on the same step);
//   * stepping after the episode ended, an action outside [0, num_actions()) or a non-finite state
//     throws (`std::logic_error` / `std::out_of_range` / `std::invalid_argument`).
#pragma once

#include <array>
#include <concepts>
#include <cstddef>
#include <span>
#include <string>
#include <string_view>

#include "core/rng.h"

namespace chdqn {

// What an environment is, as data. Bounds are those of Gymnasium's observation_space (float32;
// +-inf where Gymnasium has no bound).
struct EnvSpec {
  std::string_view id;               // Gymnasium id, e.g. "CartPole-v1"
  int obs_dim;                       // length of the observation vector
  int num_actions;                   // discrete actions 0 .. num_actions-1 (Pendulum: the default
                                     // torque levels; an env instance says num_actions())
  int max_episode_steps;             // TimeLimit: truncated when elapsed >= this
  std::span<const float> obs_low;    // observation_space.low
  std::span<const float> obs_high;   // observation_space.high
  double reward_threshold;           // Gymnasium's reward_threshold ("solved" level; Pendulum:
                                     // Gymnasium has none, see pendulum.h)
  std::string_view short_name = "";  // run folders ({env} in run_name), sweep labels: "cartpole"
};

template <std::size_t D>
struct StepResult {
  std::array<float, D> obs;  // float32 observation after the step
  double reward;
  bool terminated;  // the MDP reached a terminal state (no bootstrapping past it)
  bool truncated;   // the time limit was hit (bootstrapping continues)
};

// Clear messages for the errors every environment checks.
[[noreturn]] void throw_bad_action(std::string_view env_id, int action, int num_actions);
[[noreturn]] void throw_episode_over(std::string_view env_id, int elapsed, bool terminated);
[[noreturn]] void throw_non_finite_state(std::string_view env_id, std::span<const double> state);
void check_finite_state(std::string_view env_id, std::span<const double> state);

template <class E>
concept Environment = requires(E env, const E cenv, Rng& rng, int action,
                               const typename E::State& state) {
  typename E::State;  // std::array<double, kStateDim>
  typename E::Obs;    // std::array<float, kObsDim>
  { E::kSpec } -> std::convertible_to<EnvSpec>;
  { env.reset(rng) } -> std::same_as<typename E::Obs>;
  { env.step(action) } -> std::same_as<StepResult<std::tuple_size_v<typename E::Obs>>>;
  env.set_state(state, 0);  // set the internal state and the elapsed-step count
  { cenv.state() } -> std::same_as<const typename E::State&>;
  { cenv.elapsed_steps() } -> std::same_as<int>;
  { cenv.observation() } -> std::same_as<typename E::Obs>;
  { cenv.episode_over() } -> std::same_as<bool>;
  // Discrete actions 0 .. num_actions()-1: kSpec.num_actions, except for an env whose actions
  // are chosen at construction (Pendulum's torque levels; kSpec holds its default count).
  { cenv.num_actions() } -> std::same_as<int>;
};

// Environments that expose a height (for reward shaping): MountainCar's track height at the
// car, Acrobot's tip height.
template <class E>
concept HasHeight = requires(const E& e) {
  { e.height() } -> std::convertible_to<double>;
};

// Python's `x**2` on a float: libm pow(x, 2.0), never folded into x*x (which differs from
// glibc's pow in the last bit for some x). Acrobot and Pendulum square with it.
double python_square(double x);

// The step result of an environment type.
template <Environment E>
using StepOf = StepResult<std::tuple_size_v<typename E::Obs>>;

// Bookkeeping every environment shares: elapsed steps and whether the episode has ended.
class EpisodeClock {
 public:
  void restart(int elapsed = 0) {
    elapsed_ = elapsed;
    terminated_ = false;
    truncated_ = false;
  }
  // Called once per step with the step's termination; returns `truncated`.
  bool tick(bool terminated, int max_episode_steps) {
    ++elapsed_;
    terminated_ = terminated;
    truncated_ = elapsed_ >= max_episode_steps;
    return truncated_;
  }
  void check_can_step(std::string_view env_id) const {
    if (terminated_ || truncated_) throw_episode_over(env_id, elapsed_, terminated_);
  }
  int elapsed() const { return elapsed_; }
  bool over() const { return terminated_ || truncated_; }

 private:
  int elapsed_ = 0;
  bool terminated_ = false;
  bool truncated_ = false;
};

}  // namespace chdqn
