// StopRequest: SIGINT / SIGTERM set a flag that long loops poll at a safe point (the trainer
// checkpoints and exits; Slurm preempts with SIGTERM). The flag is the one process-wide state
// in the project, because a signal handler can reach nothing else.
#pragma once

namespace chdqn {

class StopRequest {
 public:
  // Installs handlers for SIGINT and SIGTERM (idempotent). main() calls it first thing.
  static void install();
  static bool requested();
  static int signal_number();  // the signal received, 0 if none
};

}  // namespace chdqn
