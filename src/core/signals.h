// StopRequest: SIGINT / SIGTERM / SIGHUP set a flag that long loops poll at a safe point (the
// trainer checkpoints and exits 3; Slurm preempts with SIGTERM). The flag is the one process-wide
// state in the project, because a signal handler can reach nothing else.
//
// The `chdqn` launcher (cli/launcher.cpp) starts the program with the three signals blocked, so one
// that arrives while LibTorch loads waits for install() instead of killing the process.
#pragma once

namespace chdqn {

class StopRequest {
 public:
  // Installs handlers for SIGINT, SIGTERM and SIGHUP and unblocks them: a signal that came before
  // is delivered now and sets the flag. main() calls it first thing. Idempotent.
  static void install();
  // Back to the actions the process had before install(), for commands that never poll the
  // flag: a signal received meanwhile is raised again, so it ends the process as it would have
  // without the handler (Ctrl-C stops `chdqn bench`).
  static void uninstall();
  static bool requested();
  static int signal_number();  // the signal received, 0 if none
};

}  // namespace chdqn
