// The C++ environments against trajectories recorded from Gymnasium 1.4.0
// (tests/data/gymnasium/, schema in its README): bit-exact, one step at a time and open-loop,
// every tagged edge case covered, and `chdqn replay`'s exit codes.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include <unistd.h>

#include <catch2/catch.hpp>

#include "envs/acrobot.h"
#include "envs/trajectory.h"
#include "test_util.h"

using namespace chdqn;

namespace {

using test::run_cli;

std::string data_file(const std::string& name) { return test::kData + "/gymnasium/" + name; }

}  // namespace

TEST_CASE("C++ envs are bit-exact with Gymnasium", "[gymnasium]") {
  const auto [name, env_id, episodes, steps] = GENERATE(table<std::string, std::string, int, int>({
      {"cartpole_v1.json", "CartPole-v1", 20, 3730},
      {"mountaincar_v0.json", "MountainCar-v0", 20, 2766},
      {"acrobot_v1.json", "Acrobot-v1", 20, 4149},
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

TEST_CASE("chdqn replay: exit codes and messages", "[gymnasium][cli]") {
  std::string out;
  test::TempDir tmp;
  SECTION("all three files match: exit 0") {
    CHECK(run_cli("replay " + data_file("cartpole_v1.json") + " " +
                      data_file("mountaincar_v0.json") + " " + data_file("acrobot_v1.json"),
                  &out) == 0);
    CHECK_THAT(out, Catch::Contains("CartPole-v1: 20 episodes, 3730 steps, 0 mismatches"));
    CHECK_THAT(out, Catch::Contains("MountainCar-v0: 20 episodes, 2766 steps, 0 mismatches"));
    CHECK_THAT(out, Catch::Contains("Acrobot-v1: 20 episodes, 4149 steps, 0 mismatches"));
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
