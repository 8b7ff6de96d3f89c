// Conformance tests run over every environment (OpenSpiel's RandomSimTest habit): determinism
// per seed, observations inside the spec, truncation exactly at the limit, reset distributions,
// and the bad inputs every environment must reject.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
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
      const auto r = env.step(static_cast<int>(action_rng.uniform_int(E::kSpec.num_actions)));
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
// MountainCar and Acrobot do nothing (neither reaches its goal by idling).
template <Environment E>
int survival_action(const typename E::State& s) {
  if constexpr (std::is_same_v<E, CartPole>)
    return (s[2] + 0.5 * s[3] + 0.01 * s[0] + 0.1 * s[1]) > 0 ? 1 : 0;
  return 1;
}

}  // namespace

TEMPLATE_TEST_CASE("spec is consistent", "[env][conformance]", CartPole, MountainCar, Acrobot) {
  constexpr EnvSpec spec = TestType::kSpec;
  CHECK(spec.obs_dim == static_cast<int>(std::tuple_size_v<typename TestType::Obs>));
  CHECK(spec.obs_low.size() == static_cast<std::size_t>(spec.obs_dim));
  CHECK(spec.obs_high.size() == static_cast<std::size_t>(spec.obs_dim));
  for (int i = 0; i < spec.obs_dim; ++i) CHECK(spec.obs_low[i] < spec.obs_high[i]);
  CHECK(env_spec(spec.id).id == spec.id);
}

TEMPLATE_TEST_CASE("same seed gives the same trajectory, another seed another",
                   "[env][conformance]", CartPole, MountainCar, Acrobot) {
  const auto a = random_rollout<TestType>(7, 5);
  const auto b = random_rollout<TestType>(7, 5);
  const auto c = random_rollout<TestType>(8, 5);
  CHECK(a == b);
  CHECK(a != c);
}

TEMPLATE_TEST_CASE("observations stay inside the spec bounds", "[env][conformance]", CartPole,
                   MountainCar, Acrobot) {
  Rng rng(3, Stream::kEnvReset);
  Rng actions(3, Stream::kExploration);
  TestType env;
  for (int e = 0; e < 50; ++e) {
    REQUIRE(inside(TestType::kSpec, env.reset(rng)));
    while (!env.episode_over()) {
      const auto r = env.step(static_cast<int>(actions.uniform_int(TestType::kSpec.num_actions)));
      REQUIRE(inside(TestType::kSpec, r.obs));
    }
  }
}

TEMPLATE_TEST_CASE("truncated exactly at the time limit", "[env][conformance]", CartPole,
                   MountainCar, Acrobot) {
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

TEMPLATE_TEST_CASE("bad inputs throw clear errors", "[env][conformance]", CartPole, MountainCar,
                   Acrobot) {
  Rng rng(1, Stream::kEnvReset);
  TestType env;
  env.reset(rng);
  CHECK_THROWS_WITH(env.step(-1), Catch::Contains("action -1 is outside"));
  CHECK_THROWS_WITH(env.step(TestType::kSpec.num_actions), Catch::Contains("is outside [0,"));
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
