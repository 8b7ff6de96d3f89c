// chdqn-follow: `chdqn sweep status` and `chdqn sweep eta` without LibTorch (cli/sweep_follow.h).
// The launcher (cli/launcher.cpp) runs it for those two commands, with SIGINT and SIGTERM
// blocked as for every command; neither command writes anything a signal could tear (status
// --update replaces plan.tsv atomically), so they are unblocked first thing, with the default
// actions.
#include <csignal>
#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include "cli/commands.h"
#include "cli/sweep_follow.h"
#include "core/signals.h"
#include "core/version.h"

int main(int argc, char** argv) {
  using namespace chdqn::cli;
  // Process-wide settings, as chdqn-torch's main: a file-size limit fails the write (status
  // --update exits 1), not the process; the signals the launcher blocked are unblocked.
  std::signal(SIGXFSZ, SIG_IGN);
  chdqn::StopRequest::uninstall();
  CLI::App app{"chdqn sweep status|eta: follow a sweep (the rest of chdqn: chdqn --help)"};
  app.set_version_flag("--version", std::string(chdqn::build_info().version) + " (" +
                                        chdqn::build_info().git_commit + ")");
  auto* sweep = app.add_subcommand("sweep", "Follow sweeps (experiments/run_sweep.sh runs them)");
  app.require_subcommand(1);
  sweep->require_subcommand(1);
  const SweepFollowCommands follow = add_sweep_follow_commands(*sweep);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }
  try {
    return finish_output("sweep", follow.run());
  } catch (const std::exception& e) {  // the message, on one line
    std::fprintf(stderr, "chdqn sweep: error: %s\n", e.what());
    return kExitProblem;
  }
}
