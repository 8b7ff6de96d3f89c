// chdqn: the command line. `chdqn --help` lists the subcommands; each lives in cmd_<name>.cpp.
#include <csignal>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli/commands.h"
#include "core/runtime.h"
#include "core/signals.h"
#include "core/version.h"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

int main(int argc, char** argv) {
  using namespace chdqn::cli;
  // Process-wide settings, once, here at the edge (nothing deeper changes them). The stop
  // request comes first, before anything can be written: SIGINT/SIGTERM from now on (and from
  // the launcher's exec on, cli/launcher.cpp) end a training run with a checkpoint and exit 3.
  chdqn::StopRequest::install();
  std::signal(SIGXFSZ,
              SIG_IGN);  // a file-size limit fails the write (a failed run), not the process
  chdqn::configure_allocator();
  chdqn::install_torch_warning_filter();
  CLI::App app{"chdqn: Chebyshev-DQN (Yazdannik et al.) and its baselines, in C++/LibTorch"};
  app.set_version_flag("--version", std::string(chdqn::build_info().version) + " (" +
                                        chdqn::build_info().git_commit + ")");
  app.require_subcommand(1);
  // Logs and progress go to stderr; stdout carries results.
  spdlog::set_default_logger(spdlog::stderr_color_mt("chdqn"));
  spdlog::set_pattern("%Y-%m-%d %H:%M:%S %^%l%$ %v");

  const std::vector<Command> commands = {
      add_replay_command(app),  add_params_command(app), add_train_command(app),
      add_sweep_command(app),   add_bench_command(app),  add_config_command(app),
      add_formats_command(app),
  };

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }
  for (const Command& c : commands) {
    if (!c.app->parsed()) continue;
    // Only training polls the stop request; every other command keeps the default actions.
    if (c.app->get_name() != "train") chdqn::StopRequest::uninstall();
    try {
      return finish_output(c.app->get_name(), c.run());
    } catch (const std::exception& e) {  // one line, never a raw LibTorch backtrace
      std::fprintf(stderr, "chdqn %s: error: %s\n", c.app->get_name().c_str(),
                   chdqn::one_line(e).c_str());
      return kExitProblem;
    }
  }
  return kExitBadInput;
}
