// Trajectories recorded from Gymnasium (schema_version 1, tests/data/gymnasium/README.md) and
// their replay through the C++ environments, field by field, with exact (==) comparisons.
//
// Two checks per file, both required to pass:
//   * one-step: from each recorded state `s` (at elapsed t-1), step the recorded action and
//     compare obs, reward, terminated, truncated and the next state;
//   * open-loop: from each episode's start_state, replay all actions and compare every step
//     (meaningful only once the port is bit-exact: CartPole amplifies one ulp into O(1)).
//
// Actions are checked on load: for a discrete env an integer in [0, num_actions) (1.5 or 2^40
// is an error, never truncated or wrapped); for Pendulum-v1 any finite torque, passed to
// step_torque as recorded (the env clips it, as Gymnasium does). A file with no episodes is an
// error too: nothing would be compared.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace chdqn {

struct RecordedStep {
  int t = 0;                // elapsed steps after this step (1-based)
  std::vector<double> s;    // internal state before the step
  double a = 0;             // action: a discrete env's action index, or Pendulum's torque
  std::vector<double> obs;  // float32 observation after the step, as its exact double
  double r = 0;
  bool term = false;
  bool trunc = false;
};

struct RecordedEpisode {
  int id = 0;
  std::string kind;
  std::vector<std::string> tags;
  std::vector<double> start_state;
  std::vector<double> start_obs;
  std::vector<double> final_state;
  std::vector<RecordedStep> steps;
};

struct TrajectoryFile {
  std::string path;
  std::string env_id;
  int max_episode_steps = 0;
  std::vector<RecordedEpisode> episodes;
};

// A file that cannot be read or does not follow the schema; the message names file and problem.
class TrajectoryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Reads and checks a file (schema, known env id, valid actions); throws TrajectoryError.
TrajectoryFile load_trajectory_file(const std::string& path);

enum class ReplayMode { kOneStep, kOpenLoop };

struct Mismatch {
  ReplayMode mode;
  int episode;        // episode id
  int step;           // elapsed step t (0 = the reset observation)
  std::string field;  // e.g. "obs[2]", "reward", "terminated", "state[1]"
  std::string expected;
  std::string got;
};

struct ReplayReport {
  std::string env_id;
  int episodes = 0;
  int steps = 0;
  int mismatches = 0;  // steps (or reset observations) where any field differs, either mode
  std::optional<Mismatch> first;
};

// Replays both checks. Throws TrajectoryError for an unknown env id, wrong vector sizes or a
// file without episodes.
ReplayReport replay_trajectories(const TrajectoryFile& file);

std::string to_string(ReplayMode mode);

}  // namespace chdqn
