// The C++ environments against trajectories recorded from Gymnasium 1.4.0
// (tests/data/gymnasium/, schema in its README): bit-exact, one step at a time and open-loop,
// every tagged edge case covered, and `chdqn replay`'s exit codes.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>

#include <unistd.h>

#include <catch2/catch.hpp>

#include "envs/acrobot.h"
#include "envs/pendulum.h"
#include "envs/trajectory.h"
#include "test_util.h"

using namespace chdqn;

namespace {

using test::run_cli;

std::string data_file(const std::string& name) { return test::kData + "/gymnasium/" + name; }

// A copy of a recorded file in `dir` whose first step's action reads `action` (JSON text).
std::string with_first_action(const test::TempDir& dir, const std::string& name,
                              const std::string& action) {
  std::string text = test::slurp(data_file(name));
  const auto pos = text.find("\"a\": ");
  REQUIRE(pos != std::string::npos);
  const auto end = text.find(',', pos);
  text.replace(pos, end - pos, "\"a\": " + action);
  const std::string path =
      dir / ("action_" + std::to_string(std::hash<std::string>{}(action)) + "_" + name);
  std::ofstream(path) << text;
  return path;
}

}  // namespace

TEST_CASE("C++ envs are bit-exact with Gymnasium", "[gymnasium]") {
  const auto [name, env_id, episodes, steps] = GENERATE(table<std::string, std::string, int, int>({
      {"cartpole_v1.json", "CartPole-v1", 20, 3730},
      {"mountaincar_v0.json", "MountainCar-v0", 20, 2766},
      {"acrobot_v1.json", "Acrobot-v1", 20, 4149},
      {"pendulum_v1.json", "Pendulum-v1", 18, 3600},
  }));
  CAPTURE(name);
  const TrajectoryFile file = load_trajectory_file(data_file(name));
  REQUIRE(file.env_id == env_id);
  const ReplayReport report = replay_trajectories(file);
  CHECK(report.episodes == episodes);
  CHECK(report.steps == steps);
  if (report.first) {
    const Mismatch& m = *report.first;
    FAIL_CHECK(to_string(m.mode) << " episode " << m.episode << " step " << m.step << " " << m.field
                                 << ": expected " << m.expected << ", got " << m.got);
  }
  CHECK(report.mismatches == 0);
}

TEST_CASE("the recorded trajectories cover every documented edge case", "[gymnasium]") {
  // The tags named in tests/data/gymnasium/README.md; the replay above checks each of them.
  const std::vector<std::pair<std::string, std::vector<std::string>>> expected = {
      {"cartpole_v1.json",
       {"terminated_and_truncated_same_step", "terminated_one_step_before_time_limit",
        "x_exactly_at_threshold_not_terminated", "theta_exactly_at_threshold_not_terminated",
        "x_terminates_in_f64_but_f32_obs_equals_f32_threshold",
        "theta_terminates_in_f64_but_f32_obs_equals_f32_threshold", "truncated"}},
      {"mountaincar_v0.json",
       {"terminated_and_truncated_same_step", "terminated_one_step_before_time_limit",
        "left_wall_velocity_reset_to_0", "velocity_clipped_to_max_speed",
        "position_past_goal_but_velocity_negative_not_terminated", "goal_reached", "truncated"}},
      {"acrobot_v1.json",
       {"terminated_and_truncated_same_step", "terminated_one_step_before_time_limit",
        "dtheta1_clipped_to_4pi", "dtheta2_clipped_to_9pi", "angle_wrapped",
        "goal_reached_reward_0", "reset_obs_float32_trig_differs_from_float64_trig", "truncated"}},
      {"pendulum_v1.json",
       {"truncated", "theta_outside_[-pi,pi]_(state_is_never_wrapped)", "full_rotation",
        "angle_normalize_negative_dividend",
        "angle_normalize_remainder_zero_(theta=odd_multiple_of_pi)", "thdot_clipped_to_+8",
        "thdot_clipped_to_-8", "torque_clipped_to_+2", "torque_clipped_to_-2", "tiny_torque",
        "reward_is_negative_zero", "reached_top", "balanced_at_top_at_end",
        "start_thdot_outside_max_speed", "start_theta_outside_[-pi,pi]", "zero_torque_only"}},
  };
  for (const auto& [name, tags] : expected) {
    const TrajectoryFile file = load_trajectory_file(data_file(name));
    std::set<std::string> seen;
    for (const auto& ep : file.episodes) seen.insert(ep.tags.begin(), ep.tags.end());
    for (const auto& tag : tags) {
      CAPTURE(name, tag);
      CHECK(seen.count(tag) == 1);
    }
  }
}

TEST_CASE("edge cases, one by one", "[gymnasium][edge]") {
  const auto episode_with = [](const std::string& name, const std::string& tag) {
    const TrajectoryFile file = load_trajectory_file(data_file(name));
    for (const auto& ep : file.episodes) {
      for (const auto& t : ep.tags) {
        if (t == tag) {
          TrajectoryFile one = file;
          one.episodes = {ep};
          return one;
        }
      }
    }
    FAIL("no episode tagged " << tag);
    return file;
  };
  const auto [name, tag] = GENERATE(table<std::string, std::string>({
      {"cartpole_v1.json", "terminated_and_truncated_same_step"},
      {"cartpole_v1.json", "x_exactly_at_threshold_not_terminated"},
      {"cartpole_v1.json", "theta_exactly_at_threshold_not_terminated"},
      {"cartpole_v1.json", "x_terminates_in_f64_but_f32_obs_equals_f32_threshold"},
      {"cartpole_v1.json", "theta_terminates_in_f64_but_f32_obs_equals_f32_threshold"},
      {"mountaincar_v0.json", "terminated_and_truncated_same_step"},
      {"mountaincar_v0.json", "left_wall_velocity_reset_to_0"},
      {"mountaincar_v0.json", "velocity_clipped_to_max_speed"},
      {"mountaincar_v0.json", "position_past_goal_but_velocity_negative_not_terminated"},
      {"acrobot_v1.json", "terminated_and_truncated_same_step"},
      {"acrobot_v1.json", "dtheta1_clipped_to_4pi"},
      {"acrobot_v1.json", "dtheta2_clipped_to_9pi"},
      {"acrobot_v1.json", "reset_obs_float32_trig_differs_from_float64_trig"},
      {"pendulum_v1.json", "angle_normalize_negative_dividend"},
      {"pendulum_v1.json", "angle_normalize_remainder_zero_(theta=odd_multiple_of_pi)"},
      {"pendulum_v1.json", "thdot_clipped_to_+8"},
      {"pendulum_v1.json", "thdot_clipped_to_-8"},
      {"pendulum_v1.json", "torque_clipped_to_+2"},
      {"pendulum_v1.json", "reward_is_negative_zero"},
      {"pendulum_v1.json", "start_thdot_outside_max_speed"},
      {"pendulum_v1.json", "start_theta_outside_[-pi,pi]"},
      {"pendulum_v1.json", "balanced_at_top_at_end"},
  }));
  CAPTURE(name, tag);
  const TrajectoryFile one = episode_with(name, tag);
  const ReplayReport report = replay_trajectories(one);
  CHECK(report.steps > 0);
  CHECK(report.mismatches == 0);
  if (tag == "terminated_and_truncated_same_step") {
    const auto& last = one.episodes[0].steps.back();
    CHECK(last.term);
    CHECK(last.trunc);
  }
}

TEST_CASE("numpy's float32 sin/cos kernel differs from float64 trig where Gymnasium's does",
          "[gymnasium][acrobot]") {
  // Episode 10's reset observation (see its description in acrobot_v1.json).
  const float t1 = -0.013898981735110283F;
  CHECK(static_cast<double>(numpy_sinf(t1)) == -0.013898533768951893);
  CHECK(static_cast<double>(static_cast<float>(std::sin(static_cast<double>(t1)))) ==
        -0.013898534700274467);
  // Far from the reduction boundary both agree with libm to within one ulp.
  for (float x = -3.0F; x <= 3.0F; x += 0.37F) {
    CHECK(std::abs(numpy_cosf(x) - std::cos(x)) <= 2e-7F);
    CHECK(std::abs(numpy_sinf(x) - std::sin(x)) <= 2e-7F);
  }
}

TEST_CASE("Pendulum: rewards bit-identical (the sign of -0.0 too), torques clipped by the env",
          "[gymnasium][pendulum]") {
  const TrajectoryFile file = load_trajectory_file(data_file("pendulum_v1.json"));
  int negative_zero = 0;
  int out_of_range = 0;
  int clipped_velocity = 0;
  for (const auto& ep : file.episodes) {
    for (const auto& rec : ep.steps) {
      Pendulum env;
      env.set_state({rec.s[0], rec.s[1]}, rec.t - 1);
      const auto got = env.step_torque(rec.a);
      CAPTURE(ep.id, rec.t);
      REQUIRE(std::signbit(got.reward) == std::signbit(rec.r));
      REQUIRE(got.reward == rec.r);
      negative_zero += got.reward == 0.0 && std::signbit(got.reward) ? 1 : 0;
      out_of_range += std::abs(rec.a) > Pendulum::kMaxTorque ? 1 : 0;
      clipped_velocity += std::abs(env.state()[1]) == Pendulum::kMaxSpeed ? 1 : 0;
      // Every observation after a step is inside the exact normaliser bounds.
      for (int i = 0; i < 3; ++i) {
        REQUIRE(got.obs[i] >= Pendulum::kNormalizerLow[i]);
        REQUIRE(got.obs[i] <= Pendulum::kNormalizerHigh[i]);
      }
    }
  }
  // The file exercises what the README says it does.
  CHECK(negative_zero == 30);
  CHECK(out_of_range == 97);
  CHECK(clipped_velocity >= 200);
}

TEST_CASE("recorded actions are checked on load, never truncated or wrapped", "[gymnasium]") {
  test::TempDir tmp;
  const auto load_error = [&](const std::string& name, const std::string& action) {
    const std::string path = with_first_action(tmp, name, action);
    try {
      load_trajectory_file(path);
    } catch (const TrajectoryError& e) {
      const std::string what = e.what();
      CHECK_THAT(what, Catch::StartsWith(path + ": "));
      return what;
    }
    return std::string("no error");
  };
  SECTION("Pendulum: a torque must be a finite number") {
    for (const std::string a : {R"("abc")", R"("0.5")", "[0.5]", "null", "true", "{}"}) {
      CAPTURE(a);
      CHECK_THAT(load_error("pendulum_v1.json", a),
                 Catch::EndsWith("episodes[0].steps[0].a: the action must be a torque (a "
                                 "number), got " +
                                 a));
    }
    for (const std::string a : {R"("inf")", R"("-inf")", R"("nan")"}) {
      CAPTURE(a);
      CHECK_THAT(load_error("pendulum_v1.json", a),
                 Catch::EndsWith("episodes[0].steps[0].a: the torque must be finite, got " + a));
    }
    // Too large for a double: the JSON reader refuses it (and the message names the file).
    CHECK_THAT(load_error("pendulum_v1.json", "1e400"),
               Catch::Contains("not valid JSON") && Catch::Contains("1e400"));
  }
  SECTION("Pendulum: any finite torque is valid, as recorded; the env clips it") {
    // The first recorded torque is -1.0189...; each of these changes the first step only.
    for (const std::string a : {"-7.5", "2", "1e300", "-2.0000000000000004", "0"}) {
      CAPTURE(a);
      const TrajectoryFile file =
          load_trajectory_file(with_first_action(tmp, "pendulum_v1.json", a));
      CHECK(file.episodes[0].steps[0].a == std::stod(a));
      const ReplayReport r = replay_trajectories(file);
      REQUIRE(r.first);
      CHECK(r.first->episode == 0);
      CHECK(r.first->step == 1);
    }
  }
  SECTION("a discrete action must be an integer in [0, num_actions)") {
    for (const std::string a :
         {"1.5", "0.5", "-0.25", "1e-300", R"("0")", "null", "[0]", "false"}) {
      CAPTURE(a);
      CHECK_THAT(load_error("acrobot_v1.json", a),
                 Catch::EndsWith("episodes[0].steps[0].a: the action must be an integer in [0, 3) "
                                 "for Acrobot-v1, got " +
                                 a));
    }
    for (const std::string a : {"1099511627776", "18446744073709551615", "-1", "2", "-0.0"}) {
      CAPTURE(a);
      const std::string what = load_error("cartpole_v1.json", a);
      if (a == "-0.0") {
        CHECK(what == "no error");  // -0.0 is the integer 0
      } else {
        CHECK_THAT(what, Catch::EndsWith("episodes[0].steps[0].a: action " + a +
                                         " is outside [0, 2) for CartPole-v1"));
      }
    }
    CHECK_THAT(load_error("cartpole_v1.json", "1e300"),
               Catch::EndsWith("action 1e+300 is outside [0, 2) for CartPole-v1"));
    CHECK_THAT(load_error("mountaincar_v0.json", "3"),
               Catch::EndsWith("action 3 is outside [0, 3) for MountainCar-v0"));
    // An integer written as a float is that integer: the first recorded action is 0.
    const TrajectoryFile file =
        load_trajectory_file(with_first_action(tmp, "cartpole_v1.json", "0.0"));
    CHECK(replay_trajectories(file).mismatches == 0);
  }
}

TEST_CASE("chdqn replay: exit codes and messages", "[gymnasium][cli]") {
  std::string out;
  test::TempDir tmp;
  SECTION("all four files match: exit 0") {
    CHECK(run_cli("replay " + data_file("cartpole_v1.json") + " " +
                      data_file("mountaincar_v0.json") + " " + data_file("acrobot_v1.json") + " " +
                      data_file("pendulum_v1.json"),
                  &out) == 0);
    CHECK_THAT(out, Catch::Contains("CartPole-v1: 20 episodes, 3730 steps, 0 mismatches"));
    CHECK_THAT(out, Catch::Contains("MountainCar-v0: 20 episodes, 2766 steps, 0 mismatches"));
    CHECK_THAT(out, Catch::Contains("Acrobot-v1: 20 episodes, 4149 steps, 0 mismatches"));
    CHECK_THAT(out, Catch::Contains("Pendulum-v1: 18 episodes, 3600 steps, 0 mismatches"));
  }
  SECTION("Pendulum: any finite torque is valid, the env clips it (exit 1: -7.5 is not -1.02)") {
    CHECK(run_cli("replay " + with_first_action(tmp, "pendulum_v1.json", "-7.5"), &out) == 1);
    CHECK_THAT(out, Catch::Contains("Pendulum-v1: 18 episodes, 3600 steps,") &&
                        Catch::Contains("first mismatch (one-step): episode 0, step 1"));
  }
  SECTION("Pendulum: a non-numeric or non-finite torque, exit 2") {
    std::string path = with_first_action(tmp, "pendulum_v1.json", R"("abc")");
    CHECK(run_cli("replay " + path, &out) == 2);
    CHECK_THAT(out, Catch::Contains(path + ": episodes[0].steps[0].a: the action must be a "
                                           "torque (a number), got \"abc\""));
    path = with_first_action(tmp, "pendulum_v1.json", R"("inf")");
    CHECK(run_cli("replay " + path, &out) == 2);
    CHECK_THAT(out, Catch::Contains(path + ": episodes[0].steps[0].a: the torque must be finite, "
                                           "got \"inf\""));
  }
  SECTION("a discrete action that is not an integer (1.5), exit 2: never truncated") {
    const std::string path = with_first_action(tmp, "cartpole_v1.json", "1.5");
    CHECK(run_cli("replay " + path, &out) == 2);
    CHECK_THAT(out, Catch::Contains(path + ": episodes[0].steps[0].a: the action must be an "
                                           "integer in [0, 2) for CartPole-v1, got 1.5"));
  }
  SECTION("a discrete action out of range (2^40), exit 2 naming the range") {
    const std::string path = with_first_action(tmp, "cartpole_v1.json", "1099511627776");
    CHECK(run_cli("replay " + path, &out) == 2);
    CHECK_THAT(out, Catch::Contains(path + ": episodes[0].steps[0].a: action 1099511627776 is "
                                           "outside [0, 2) for CartPole-v1"));
  }
  SECTION("no episodes: nothing was compared, exit 2") {
    const std::string path = tmp / "empty.json";
    std::ofstream(path)
        << R"({"schema_version": 1, "env_id": "CartPole-v1", "max_episode_steps": 500, "episodes": []})";
    CHECK(run_cli("replay " + path, &out) == 2);
    CHECK_THAT(out, Catch::Contains(path + ": no episodes: nothing was compared"));
    CHECK_THAT(out, !Catch::Contains("0 mismatches"));
  }
  SECTION("a directory: exit 2 naming it") {
    const std::string dir = tmp / "trajectories";
    std::filesystem::create_directories(dir);
    CHECK(run_cli("replay " + dir, &out) == 2);
    CHECK_THAT(out, Catch::Contains(dir + ": is a directory, not a trajectory file"));
    // The other files given are still replayed.
    CHECK(run_cli("replay " + dir + " " + data_file("pendulum_v1.json"), &out) == 2);
    CHECK_THAT(out, Catch::Contains("Pendulum-v1: 18 episodes, 3600 steps, 0 mismatches"));
  }
  SECTION("an unknown env: exit 2 naming the known ones") {
    const std::string path = tmp / "pong.json";
    std::ofstream(path)
        << R"({"schema_version": 1, "env_id": "Pong-v5", "max_episode_steps": 500, "episodes": []})";
    CHECK(run_cli("replay " + path, &out) == 2);
    CHECK_THAT(out, Catch::Contains(path + ": unknown environment 'Pong-v5'") &&
                        Catch::Contains("Pendulum-v1"));
  }
  SECTION("a corrupted value: exit 1 with the first mismatch") {
    std::ifstream in(data_file("mountaincar_v0.json"));
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    // Flip the first recorded reward of the first episode from -1.0 to -2.0.
    const auto pos = text.find("\"r\": -1.0");
    REQUIRE(pos != std::string::npos);
    text.replace(pos, 9, "\"r\": -2.0");
    const std::string path = tmp / "corrupt.json";
    std::ofstream(path) << text;
    CHECK(run_cli("replay " + path, &out) == 1);
    CHECK_THAT(out, Catch::Contains("MountainCar-v0: 20 episodes, 2766 steps, 2 mismatches"));
    CHECK_THAT(out, Catch::Contains("episode 0, step 1, field reward: expected -2, got -1"));
    std::remove(path.c_str());
  }
  SECTION("a truncated file: exit 2 naming the file") {
    const std::string path = tmp / "truncated.json";
    std::ofstream(path) << "{\"schema_version\": 1, \"env_id\": \"CartPole-v1\", \"episo";
    CHECK(run_cli("replay " + path, &out) == 2);
    CHECK_THAT(out, Catch::Contains(path) && Catch::Contains("not valid JSON"));
    std::remove(path.c_str());
  }
  SECTION("a missing file: exit 2 naming the file") {
    CHECK(run_cli("replay /nonexistent/trajectory.json", &out) == 2);
    CHECK_THAT(out, Catch::Contains("/nonexistent/trajectory.json: cannot open file"));
  }
  SECTION("a file of another schema: exit 2 naming the key") {
    const std::string path = tmp / "schema.json";
    std::ofstream(path)
        << R"({"schema_version": 1, "env_id": "CartPole-v1", "max_episode_steps": 500, "episodes": [{"id": 0}]})";
    CHECK(run_cli("replay " + path, &out) == 2);
    CHECK_THAT(out, Catch::Contains("episodes[0]: missing key 'kind'"));
    std::remove(path.c_str());
  }
}
