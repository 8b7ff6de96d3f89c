// The `chdqn` subcommands. Each `add_*` registers one subcommand on the app and returns the
// function that runs it; the function returns the process exit code.
//
// Exit codes shared by every subcommand: 0 success, 1 the job ran and found a problem
// (mismatches, failed runs, diverged training), 2 bad input (file, key, value), 3 interrupted
// by a signal after saving a checkpoint (rerun with --resume).
#pragma once

#include <sched.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <string>
#include <thread>

#include <fmt/format.h>

#include <CLI/CLI.hpp>

namespace chdqn::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitProblem = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitInterrupted = 3;

// A CLI11 check that an integer option lies in [lo, hi], with a message that says so in those
// words ("--threads: must be an integer in [1, 2] (got 0)"), not CLI11's generic range text.
inline CLI::Validator integer_in(int64_t lo, int64_t hi, const std::string& why = "") {
  return CLI::Validator(
      [lo, hi, why](std::string& text) -> std::string {
        int64_t v = 0;
        std::size_t used = 0;
        try {
          v = std::stoll(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        const std::string range = hi == std::numeric_limits<int64_t>::max()
                                      ? fmt::format(">= {}", lo)
                                      : fmt::format("in [{}, {}]", lo, hi);
        if (used == 0 || used != text.size() || v < lo || v > hi) {
          return fmt::format("must be an integer {}{} (got '{}')", range,
                             why.empty() ? "" : " (" + why + ")", text);
        }
        return "";
      },
      hi == std::numeric_limits<int64_t>::max() ? fmt::format("INT>={}", lo)
                                                : fmt::format("INT in [{}, {}]", lo, hi));
}

// A CLI11 check that an option's value is not empty (`--out ''` would otherwise mean "not
// given" and silently use the default).
inline CLI::Validator non_empty_value() {
  return CLI::Validator(
      [](std::string& text) -> std::string { return text.empty() ? "must not be empty" : ""; },
      "TEXT");
}

// The cores this process may run on (sched_getaffinity; hardware_concurrency if unknown): the
// most compute threads a run or benchmark may ask for.
inline int usable_cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1U, std::thread::hardware_concurrency());
}

// The exit code once a command has run: its own, unless what it printed could not all be
// written (stdout a full disk, /dev/full, a closed pipe): then a message and exit 1, so a
// caller that moves the output into place (run_sweep.sh's plan.tsv) never takes a cut one.
inline int finish_output(const std::string& command, int code) {
  errno = 0;
  if (std::fflush(stdout) != 0 || std::ferror(stdout) != 0) {
    const int err = errno;
    std::fprintf(stderr, "chdqn %s: error: cannot write the output to stdout: %s\n",
                 command.c_str(), err != 0 ? std::strerror(err) : "write error");
    return code == kExitOk ? kExitProblem : code;
  }
  return code;
}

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
Command add_formats_command(CLI::App& app);

}  // namespace chdqn::cli
