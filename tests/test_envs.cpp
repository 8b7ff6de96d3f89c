// Conformance tests run over every environment (OpenSpiel's RandomSimTest habit): determinism
// per seed, observations inside the spec, truncation exactly at the limit, reset distributions,
// and the bad inputs every environment must reject.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include "envs/registry.h"

using namespace chdqn;

namespace {

template <Environment E>
std::vector<float> random_rollout(std::uint64_t seed, int episodes) {
  Rng reset_rng(seed, Stream::kEnvReset);
  Rng action_rng(seed, Stream::kExploration);
  E env;
  std::vector<float> trace;
  for (int e = 0; e < episodes; ++e) {
    auto obs = env.reset(reset_rng);
    trace.insert(trace.end(), obs.begin(), obs.end());
    while (!env.episode_over()) {
      const auto r = env.step(static_cast<int>(action_rng.uniform_int(env.num_actions())));
      trace.insert(trace.end(), r.obs.begin(), r.obs.end());
      trace.push_back(static_cast<float>(r.reward));
    }
  }
  return trace;
}

template <class Obs>
bool inside(const EnvSpec& spec, const Obs& obs) {
  for (int i = 0; i < spec.obs_dim; ++i) {
    if (!(obs[i] >= spec.obs_low[i] && obs[i] <= spec.obs_high[i])) return false;
  }
  return true;
}

// A policy that keeps each env alive until the time limit: CartPole balanced by a PD law,
// MountainCar and Acrobot do nothing (neither reaches its goal by idling); Pendulum never
// terminates.
template <Environment E>
int survival_action(const typename E::State& s) {
  if constexpr (std::is_same_v<E, CartPole>)
    return (s[2] + 0.5 * s[3] + 0.01 * s[0] + 0.1 * s[1]) > 0 ? 1 : 0;
  return 1;
}

}  // namespace

TEMPLATE_LIST_TEST_CASE("spec is consistent", "[env][conformance]", RegisteredEnvs) {
  constexpr EnvSpec spec = TestType::kSpec;
  CHECK(spec.obs_dim == static_cast<int>(std::tuple_size_v<typename TestType::Obs>));
  CHECK(spec.obs_low.size() == static_cast<std::size_t>(spec.obs_dim));
  CHECK(spec.obs_high.size() == static_cast<std::size_t>(spec.obs_dim));
  for (int i = 0; i < spec.obs_dim; ++i) CHECK(spec.obs_low[i] < spec.obs_high[i]);
  CHECK(env_spec(spec.id).id == spec.id);
  const TestType env;
  CHECK(env.num_actions() == spec.num_actions);
  CHECK(spec.num_actions >= 2);

  // The default normaliser bounds: one finite interval per observation dimension, and the
  // registry returns the class's own arrays.
  REQUIRE(TestType::kNormalizerLow.size() == static_cast<std::size_t>(spec.obs_dim));
  REQUIRE(TestType::kNormalizerHigh.size() == static_cast<std::size_t>(spec.obs_dim));
  for (int i = 0; i < spec.obs_dim; ++i) {
    CHECK(std::isfinite(TestType::kNormalizerLow[i]));
    CHECK(std::isfinite(TestType::kNormalizerHigh[i]));
    CHECK(TestType::kNormalizerLow[i] < TestType::kNormalizerHigh[i]);
  }
  const NormalizerBounds b = default_normalizer_bounds(spec.id);
  CHECK(b.low.data() == TestType::kNormalizerLow.data());
  CHECK(b.high.data() == TestType::kNormalizerHigh.data());
  CHECK(b.low.size() == TestType::kNormalizerLow.size());
  CHECK(b.high.size() == TestType::kNormalizerHigh.size());
}

TEST_CASE("the registry: one table of names, every id reaches its class", "[env][conformance]") {
  CHECK(kEnvIds == std::array<std::string_view, 4>{"CartPole-v1", "MountainCar-v0", "Acrobot-v1",
                                                   "Pendulum-v1"});
  const std::vector<std::pair<std::string_view, std::string_view>> names = {
      {"CartPole-v1", "cartpole"},
      {"MountainCar-v0", "mountaincar"},
      {"Acrobot-v1", "acrobot"},
      {"Pendulum-v1", "pendulum"}};
  for (const auto& [id, name] : names) {
    CAPTURE(id);
    CHECK(short_env_name(id) == name);
    CHECK(env_id_from_short(name) == id);
    CHECK(visit_env(id, []<Environment E>() { return E::kSpec.id; }) == id);
    CHECK(env_spec(id).id == id);
  }
  CHECK_THROWS_WITH(short_env_name("Pong-v5"), Catch::Contains("unknown environment 'Pong-v5'") &&
                                                   Catch::Contains("Pendulum-v1"));
  CHECK_THROWS_WITH(env_id_from_short("CartPole-v1"),
                    Catch::Contains("unknown environment short name 'CartPole-v1'") &&
                        Catch::Contains("cartpole, mountaincar, acrobot, pendulum"));
  CHECK_THROWS_AS(visit_env("pendulum", []<Environment E>() { return 0; }), std::invalid_argument);
  CHECK_THROWS_AS(default_normalizer_bounds("Pong-v5"), std::invalid_argument);

  // Reward shaping needs a height: MountainCar and Acrobot have one.
  STATIC_REQUIRE(HasHeight<MountainCar>);
  STATIC_REQUIRE(HasHeight<Acrobot>);
  STATIC_REQUIRE_FALSE(HasHeight<CartPole>);
  STATIC_REQUIRE_FALSE(HasHeight<Pendulum>);
}

TEST_CASE("default normaliser bounds: the values and why", "[env][conformance]") {
  // docs/networks.md: CartPole's x and theta are the termination thresholds and its velocities
  // chosen scales; the other envs' bounds are exact, the observation space itself.
  const double theta = 12 * 2 * 3.141592653589793 / 360;
  CHECK(CartPole::kNormalizerLow == std::array<double, 4>{-2.4, -3.0, -theta, -3.5});
  CHECK(CartPole::kNormalizerHigh == std::array<double, 4>{2.4, 3.0, theta, 3.5});
  CHECK(MountainCar::kNormalizerLow == std::array<double, 2>{-1.2, -0.07});
  CHECK(MountainCar::kNormalizerHigh == std::array<double, 2>{0.6, 0.07});
  const double pi = 3.141592653589793;
  CHECK(Acrobot::kNormalizerLow == std::array<double, 6>{-1, -1, -1, -1, -4 * pi, -9 * pi});
  CHECK(Acrobot::kNormalizerHigh == std::array<double, 6>{1, 1, 1, 1, 4 * pi, 9 * pi});
  CHECK(Pendulum::kNormalizerLow == std::array<double, 3>{-1, -1, -8});
  CHECK(Pendulum::kNormalizerHigh == std::array<double, 3>{1, 1, 8});
  // Where the bounds are exact they are the observation space (to float32).
  const auto same_as_obs_space = []<Environment E>() {
    for (int i = 0; i < E::kSpec.obs_dim; ++i) {
      if (static_cast<float>(E::kNormalizerLow[i]) != E::kSpec.obs_low[i]) return false;
      if (static_cast<float>(E::kNormalizerHigh[i]) != E::kSpec.obs_high[i]) return false;
    }
    return true;
  };
  CHECK(same_as_obs_space.operator()<MountainCar>());
  CHECK(same_as_obs_space.operator()<Acrobot>());
  CHECK(same_as_obs_space.operator()<Pendulum>());
  CHECK_FALSE(same_as_obs_space.operator()<CartPole>());
}

TEMPLATE_LIST_TEST_CASE("same seed gives the same trajectory, another seed another",
                        "[env][conformance]", RegisteredEnvs) {
  const auto a = random_rollout<TestType>(7, 5);
  const auto b = random_rollout<TestType>(7, 5);
  const auto c = random_rollout<TestType>(8, 5);
  CHECK(a == b);
  CHECK(a != c);
}

TEMPLATE_LIST_TEST_CASE("observations stay inside the spec bounds", "[env][conformance]",
                        RegisteredEnvs) {
  Rng rng(3, Stream::kEnvReset);
  Rng actions(3, Stream::kExploration);
  TestType env;
  for (int e = 0; e < 50; ++e) {
    REQUIRE(inside(TestType::kSpec, env.reset(rng)));
    while (!env.episode_over()) {
      const auto r = env.step(static_cast<int>(actions.uniform_int(env.num_actions())));
      REQUIRE(inside(TestType::kSpec, r.obs));
    }
  }
}

TEMPLATE_LIST_TEST_CASE("truncated exactly at the time limit", "[env][conformance]",
                        RegisteredEnvs) {
  Rng rng(11, Stream::kEnvReset);
  TestType env;
  env.reset(rng);
  const int limit = TestType::kSpec.max_episode_steps;
  for (int t = 1; t <= limit; ++t) {
    const auto r = env.step(survival_action<TestType>(env.state()));
    REQUIRE_FALSE(r.terminated);
    REQUIRE(env.elapsed_steps() == t);
    REQUIRE(r.truncated == (t == limit));
  }
  CHECK(env.episode_over());
  CHECK_THROWS_AS(env.step(0), std::logic_error);
  // reset() starts a new episode.
  env.reset(rng);
  CHECK(env.elapsed_steps() == 0);
  CHECK_FALSE(env.episode_over());
}

TEMPLATE_LIST_TEST_CASE("bad inputs throw clear errors", "[env][conformance]", RegisteredEnvs) {
  Rng rng(1, Stream::kEnvReset);
  TestType env;
  env.reset(rng);
  CHECK_THROWS_WITH(env.step(-1), Catch::Contains("action -1 is outside"));
  CHECK_THROWS_WITH(env.step(env.num_actions()), Catch::Contains("is outside [0,"));
  typename TestType::State s{};
  s[0] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(env.set_state(s, 0), std::invalid_argument);
  s[0] = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(env.set_state(s, 0), Catch::Contains("non-finite state"));
}

TEST_CASE("CartPole reset is iid U[-0.05, 0.05) per component", "[env][reset]") {
  Rng rng(5, Stream::kEnvReset);
  CartPole env;
  std::array<double, 4> mean{};
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    env.reset(rng);
    for (int k = 0; k < 4; ++k) {
      const double v = env.state()[k];
      REQUIRE(v >= -0.05);
      REQUIRE(v < 0.05);
      mean[k] += v / n;
    }
  }
  for (double m : mean) CHECK(std::abs(m) < 0.002);  // sd of the mean: 0.1/sqrt(12 n) = 2e-4
}

TEST_CASE("MountainCar reset: position U[-0.6, -0.4), velocity 0", "[env][reset]") {
  Rng rng(5, Stream::kEnvReset);
  MountainCar env;
  double lo = 0;
  double hi = -1;
  for (int i = 0; i < 20000; ++i) {
    env.reset(rng);
    REQUIRE(env.state()[0] >= -0.6);
    REQUIRE(env.state()[0] < -0.4);
    REQUIRE(env.state()[1] == 0.0);
    lo = std::min(lo, env.state()[0]);
    hi = std::max(hi, env.state()[0]);
  }
  CHECK(lo < -0.599);
  CHECK(hi > -0.401);
}

TEST_CASE("Acrobot reset: U[-0.1, 0.1) cast to float32", "[env][reset]") {
  Rng rng(5, Stream::kEnvReset);
  Acrobot env;
  for (int i = 0; i < 20000; ++i) {
    env.reset(rng);
    for (double v : env.state()) {
      REQUIRE(v >= -0.1F);
      REQUIRE(v <= 0.1F);
      REQUIRE(static_cast<double>(static_cast<float>(v)) == v);
    }
  }
}

TEST_CASE("Pendulum reset: theta U[-pi, pi), theta_dot U[-1, 1), float64", "[env][reset]") {
  Rng rng(5, Stream::kEnvReset);
  Pendulum env;
  const double pi = Pendulum::kPi;
  std::array<double, 2> lo = {0, 0};
  std::array<double, 2> hi = {0, 0};
  std::array<double, 2> mean{};
  bool any_not_float32 = false;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const auto obs = env.reset(rng);
    const auto [theta, theta_dot] = env.state();
    REQUIRE(theta >= -pi);
    REQUIRE(theta < pi);
    REQUIRE(theta_dot >= -1.0);
    REQUIRE(theta_dot < 1.0);
    REQUIRE(env.elapsed_steps() == 0);
    // The observation is float32 of float64 cos/sin of the float64 angle.
    REQUIRE(obs[0] == static_cast<float>(std::cos(theta)));
    REQUIRE(obs[1] == static_cast<float>(std::sin(theta)));
    REQUIRE(obs[2] == static_cast<float>(theta_dot));
    any_not_float32 |= static_cast<double>(static_cast<float>(theta)) != theta;
    for (int k = 0; k < 2; ++k) {
      lo[k] = std::min(lo[k], env.state()[k]);
      hi[k] = std::max(hi[k], env.state()[k]);
      mean[k] += env.state()[k] / n;
    }
  }
  CHECK(any_not_float32);  // unlike Acrobot, the reset state is not rounded to float32
  CHECK(lo[0] < -pi + 0.01);
  CHECK(hi[0] > pi - 0.01);
  CHECK(lo[1] < -0.999);
  CHECK(hi[1] > 0.999);
  CHECK(std::abs(mean[0]) < 0.1);   // sd of the mean: 2pi / sqrt(12 n) = 0.013
  CHECK(std::abs(mean[1]) < 0.03);  // 2 / sqrt(12 n) = 0.004
}

TEST_CASE("Pendulum torque levels: default five, a custom list, bad lists rejected",
          "[env][pendulum]") {
  SECTION("default: -2, -1, 0, 1, 2") {
    const Pendulum env;
    CHECK(env.num_actions() == 5);
    CHECK(Pendulum::kSpec.num_actions == 5);
    CHECK(env.torque_levels() == std::vector<double>{-2.0, -1.0, 0.0, 1.0, 2.0});
  }
  SECTION("step(a) is step_torque(level a), bit for bit") {
    const std::vector<double> levels = {-2.0, -0.5, 0.25, 1.75};
    const Pendulum::State start = {2.5, -0.3};
    for (std::size_t a = 0; a < levels.size(); ++a) {
      Pendulum by_index(levels);
      Pendulum by_torque;
      by_index.set_state(start, 0);
      by_torque.set_state(start, 0);
      const auto r1 = by_index.step(static_cast<int>(a));
      const auto r2 = by_torque.step_torque(levels[a]);
      CHECK(r1.obs == r2.obs);
      CHECK(r1.reward == r2.reward);
      CHECK(by_index.state() == by_torque.state());
    }
  }
  SECTION("a custom list sets num_actions") {
    Pendulum env({-2.0, 2.0});
    CHECK(env.num_actions() == 2);
    Rng rng(1, Stream::kEnvReset);
    env.reset(rng);
    CHECK_NOTHROW(env.step(1));
    CHECK_THROWS_WITH(env.step(2), Catch::Contains("Pendulum-v1: action 2 is outside [0, 2)"));
    Pendulum nine({-2, -1.5, -1, -0.5, 0, 0.5, 1, 1.5, 2});
    CHECK(nine.num_actions() == 9);
  }
  SECTION("bad lists throw std::invalid_argument saying why") {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    const auto bad = [](std::vector<double> levels, const std::string& why) {
      CAPTURE(levels);
      CHECK_THROWS_AS(Pendulum(levels), std::invalid_argument);
      CHECK_THROWS_WITH(Pendulum(levels), Catch::Contains(why));
      CHECK_THROWS_WITH(check_torque_levels(levels), Catch::Contains(why));
    };
    bad({}, "at least 2 values");
    bad({1.0}, "at least 2 values (got [1])");
    bad({0.0, nan}, "torque level 1 is nan, not a finite number");
    bad({-inf, 0.0}, "torque level 0 is -inf, not a finite number");
    bad({0.0, 2.5}, "torque level 1 is 2.5, outside [-2, 2] (the env would clip it to 2)");
    bad({std::nextafter(-2.0, -3.0), 0.0}, "outside [-2, 2]");
    bad({-1.0, 0.0, -1.0}, "torque levels 0 and 2 are both -1");
    CHECK_NOTHROW(check_torque_levels(std::vector<double>{-2.0, 2.0}));
  }
}

TEST_CASE("Pendulum step_torque: any finite torque, clipped to [-2, 2]; non-finite throws",
          "[env][pendulum]") {
  const Pendulum::State start = {0.7, 1.3};
  const auto step_from_start = [&](double u) {
    Pendulum env;
    env.set_state(start, 0);
    const auto r = env.step_torque(u);
    return std::pair{r, env.state()};
  };
  const auto [r2, s2] = step_from_start(2.0);
  const auto [rm2, sm2] = step_from_start(-2.0);
  for (const double u : {2.0000001, 3.0, 10.0, 1e300}) {
    const auto [r, s] = step_from_start(u);
    CHECK(s == s2);
    CHECK(r.reward == r2.reward);  // the cost uses the clipped torque
  }
  for (const double u : {-3.0, -1e300}) {
    const auto [r, s] = step_from_start(u);
    CHECK(s == sm2);
    CHECK(r.reward == rm2.reward);
  }
  // A torque inside the range is used as given (no rounding to float32).
  const auto [r_in, s_in] = step_from_start(0.1);
  CHECK(s_in[1] == 1.3 + (15.0 * std::sin(0.7) + 3.0 * 0.1) * 0.05);

  Pendulum env;
  env.set_state(start, 3);
  for (const double u :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
        -std::numeric_limits<double>::infinity()}) {
    CHECK_THROWS_AS(env.step_torque(u), std::invalid_argument);
    CHECK_THROWS_WITH(env.step_torque(u),
                      Catch::Contains("Pendulum-v1: torque") && Catch::Contains("is not finite"));
  }
  CHECK(env.state() == start);  // a rejected torque changes nothing
  CHECK(env.elapsed_steps() == 3);
}

TEST_CASE("Pendulum never terminates; reward is minus the cost of the state before the step",
          "[env][pendulum]") {
  Pendulum env;
  env.set_state({Pendulum::kPi, 0.0}, 0);  // hanging down at rest
  const auto r = env.step_torque(0.0);
  // angle_normalize(pi) = -pi, so the first cost is pi**2.
  CHECK(r.reward == -std::pow(Pendulum::kPi, 2.0));
  CHECK_FALSE(r.terminated);
  // Upright at rest with no torque: cost +0.0, reward -0.0, and it stays there.
  env.set_state({0.0, 0.0}, 0);
  const auto up = env.step_torque(0.0);
  CHECK(up.reward == 0.0);
  CHECK(std::signbit(up.reward));
  CHECK(env.state() == Pendulum::State{0.0, 0.0});
  // Spinning at full speed: theta is never wrapped, theta_dot stays clipped at 8.
  env.set_state({0.0, 8.0}, 0);
  for (int t = 1; t <= 200; ++t) {
    const auto s = env.step_torque(2.0);
    REQUIRE_FALSE(s.terminated);
    REQUIRE(s.truncated == (t == 200));
    REQUIRE(env.state()[1] <= 8.0);
  }
  CHECK(env.state()[0] > 60.0);  // about 10 full turns: never wrapped
}

TEST_CASE("Pendulum angle_normalize is Python's floored modulo", "[env][pendulum]") {
  const double pi = Pendulum::kPi;
  CHECK(pendulum_angle_normalize(pi) == -pi);  // (2 pi) % (2 pi) = 0
  CHECK(pendulum_angle_normalize(-pi) == -pi);
  CHECK(pendulum_angle_normalize(0.0) == 0.0);
  CHECK(pendulum_angle_normalize(7.5) == std::fmod(7.5 + pi, 2 * pi) - pi);
  // x + pi < 0: fmod is negative, the floored modulo adds 2 pi (a plain fmod would not).
  CHECK(pendulum_angle_normalize(-20.0) == (std::fmod(-20.0 + pi, 2 * pi) + 2 * pi) - pi);
  CHECK(pendulum_angle_normalize(-20.0) >= -pi);
  // Inside [-pi, pi) it is (x + pi) - pi, which is not always x.
  CHECK(pendulum_angle_normalize(0.1) == (0.1 + pi) - pi);
  CHECK(pendulum_angle_normalize(0.1) != 0.1);
  for (double x = -50.0; x < 50.0; x += 0.731) {
    const double y = pendulum_angle_normalize(x);
    REQUIRE(y >= -pi);
    REQUIRE(y < pi);
  }
}

TEST_CASE("Pendulum observations never leave the normaliser bounds (nothing is ever clamped)",
          "[env][pendulum]") {
  // cos and sin are in [-1, 1] and theta_dot is clipped to +-8 on every step (and drawn in
  // [-1, 1) on reset), so the float32 observation is inside the exact bounds, whatever the
  // torques: random levels, random torques far outside [-2, 2], and full-speed spinning.
  const auto inside = [](const Pendulum::Obs& obs) {
    for (int i = 0; i < 3; ++i) {
      if (!(obs[i] >= Pendulum::kNormalizerLow[i] && obs[i] <= Pendulum::kNormalizerHigh[i])) {
        return false;
      }
    }
    return true;
  };
  Rng rng(9, Stream::kEnvReset);
  Rng actions(9, Stream::kExploration);
  Pendulum env;
  float max_speed = 0;
  for (int e = 0; e < 300; ++e) {
    REQUIRE(inside(env.reset(rng)));
    while (!env.episode_over()) {
      const int mode = e % 3;
      const auto r = mode == 0 ? env.step(static_cast<int>(actions.uniform_int(env.num_actions())))
                     : mode == 1
                         ? env.step_torque(actions.uniform(-50.0, 50.0))
                         : env.step_torque(env.state()[1] >= 0 ? 2.0 : -2.0);  // pump to a spin
      REQUIRE(inside(r.obs));
      max_speed = std::max(max_speed, std::abs(r.obs[2]));
    }
  }
  CHECK(max_speed == 8.0F);  // the bound is reached, so it is not looser than it needs to be
}

TEST_CASE("terminated and truncated can both be true", "[env][time_limit]") {
  // MountainCar one step from the goal at elapsed 199: the step that reaches the goal is also
  // the 200th.
  MountainCar env;
  env.set_state({0.499, 0.03}, 199);
  const auto r = env.step(2);
  CHECK(r.terminated);
  CHECK(r.truncated);
  CHECK(r.reward == -1.0);
}

TEST_CASE("Rng streams are reproducible and distinct", "[rng]") {
  Rng a(42, Stream::kReplay);
  Rng b(42, Stream::kReplay);
  Rng c(42, Stream::kExploration);
  Rng d(43, Stream::kReplay);
  std::vector<std::uint64_t> va, vb, vc, vd;
  for (int i = 0; i < 16; ++i) {
    va.push_back(a.next());
    vb.push_back(b.next());
    vc.push_back(c.next());
    vd.push_back(d.next());
  }
  CHECK(va == vb);
  CHECK(va != vc);
  CHECK(va != vd);
  // Save and restore.
  const auto saved = a.state();
  const auto x = a.next();
  a.set_state(saved);
  CHECK(a.next() == x);
  // uniform_int is in range and hits every value.
  std::array<int, 3> counts{};
  for (int i = 0; i < 3000; ++i) ++counts.at(a.uniform_int(3));
  for (int k : counts) CHECK(k > 900);
}
