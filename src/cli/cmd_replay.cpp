// chdqn replay FILE.json [FILE.json ...]: replay Gymnasium trajectories through the C++ envs.
//
// Prints per file `ENV_ID: E episodes, S steps, M mismatches` and the first mismatch in detail.
// Exit: 0 all files match exactly, 1 a mismatch, 2 a file that cannot be read or checked: not
// found, a directory, not JSON, not the schema, an unknown env, an invalid action (a discrete
// env's action not an integer in [0, num_actions); Pendulum's torque not a finite number), or no
// episodes (nothing would be compared). Every message names the file.
#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli/commands.h"
#include "envs/trajectory.h"

namespace chdqn::cli {

Command add_replay_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "replay", "Replay Gymnasium trajectory files (tests/data/gymnasium/*.json) and compare");
  auto files = std::make_shared<std::vector<std::string>>();
  cmd->add_option("files", *files, "trajectory JSON files (schema_version 1)")->required();
  return {cmd, [files]() {
            int code = kExitOk;
            for (const std::string& path : *files) {
              try {
                const TrajectoryFile file = load_trajectory_file(path);
                const ReplayReport r = replay_trajectories(file);
                fmt::print("{}: {} episodes, {} steps, {} mismatches\n", r.env_id, r.episodes,
                           r.steps, r.mismatches);
                if (r.first) {
                  const Mismatch& m = *r.first;
                  fmt::print(
                      "  first mismatch ({}): episode {}, step {}, field {}: expected {}, got {}\n",
                      to_string(m.mode), m.episode, m.step, m.field, m.expected, m.got);
                  if (code == kExitOk) code = kExitProblem;
                }
              } catch (const std::exception& e) {
                std::fflush(stdout);
                fmt::print(stderr, "chdqn replay: error: {}\n", e.what());
                code = kExitBadInput;
              }
            }
            return code;
          }};
}

}  // namespace chdqn::cli
