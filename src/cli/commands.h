// The `chdqn` subcommands. Each `add_*` registers one subcommand on the app and returns the
// function that runs it; the function returns the process exit code.
//
// Exit codes shared by every subcommand: 0 success, 1 the job ran and found a problem
// (mismatches, failed runs, diverged training), 2 bad input (file, key, value), 3 interrupted
// by a signal after saving a checkpoint (rerun with --resume).
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace chdqn::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitProblem = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitInterrupted = 3;

struct Command {
  CLI::App* app;             // the registered subcommand
  std::function<int()> run;  // runs it once parsed; returns the exit code
};

Command add_replay_command(CLI::App& app);
Command add_params_command(CLI::App& app);
Command add_train_command(CLI::App& app);
Command add_sweep_command(CLI::App& app);
Command add_bench_command(CLI::App& app);
Command add_config_command(CLI::App& app);

}  // namespace chdqn::cli
