// `chdqn sweep status` and `chdqn sweep eta`: follow a sweep from its plan.tsv and the run
// folders. Neither needs LibTorch, so they are linked into two programs: chdqn-torch (under
// `chdqn sweep`, next to `plan`) and chdqn-follow, a program without LibTorch that the launcher
// runs for these two (cli/launcher.cpp). A sweep runner asks for an ETA while its jobs use every
// core: 0.075 core-seconds a call this way, 1.14 with LibTorch loaded (docs/performance.md).
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace chdqn::cli {

struct SweepFollowCommands {
  CLI::App* status;
  CLI::App* eta;
  std::function<int()> run;  // runs whichever of the two was parsed; returns the exit code
};

// Registers `status` and `eta` on `sweep` (the `sweep` subcommand).
SweepFollowCommands add_sweep_follow_commands(CLI::App& sweep);

}  // namespace chdqn::cli
