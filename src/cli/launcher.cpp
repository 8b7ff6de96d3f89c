// chdqn: starts chdqn-torch (the program, next to this file) with SIGINT, SIGTERM and SIGHUP
// blocked.
//
// LibTorch takes about a second (more on a loaded machine; docs/performance.md) to load and
// initialise before main() runs; a SIGTERM in that window would kill the process with the default
// action (exit 143) instead of reaching the handler that makes `chdqn train` exit 3. This launcher
// uses only libc, so it blocks the three signals within a millisecond of exec; the mask survives
// execv, a signal that arrives meanwhile stays pending, and chdqn-torch's main() delivers it to the
// handler when it installs it (core/signals.h). The pid does not change (execv), so Slurm, the
// sweep runner and the run-folder lock see one process.
//
// `chdqn sweep status` and `chdqn sweep eta` go to chdqn-follow instead, the same two commands
// without LibTorch (cli/sweep_follow.h): a sweep runner calls them while its jobs use every core.
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstring>
#include <string>

namespace {

// The program next to this launcher that runs `argv`.
const char* program_for(int argc, char** argv) {
  if (argc >= 3 && std::strcmp(argv[1], "sweep") == 0 &&
      (std::strcmp(argv[2], "status") == 0 || std::strcmp(argv[2], "eta") == 0)) {
    return "chdqn-follow";
  }
  return "chdqn-torch";
}

}  // namespace

int main(int argc, char** argv) {
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGINT);
  sigaddset(&stop, SIGTERM);
  sigaddset(&stop, SIGHUP);
  sigprocmask(SIG_BLOCK, &stop, nullptr);

  char self[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof(self) - 1);
  std::string dir = n > 0 ? std::string(self, static_cast<std::size_t>(n)) : argv[0];
  dir = dir.substr(0, dir.rfind('/') + 1);
  std::string program = dir + program_for(argc, argv);
  execv(program.c_str(), argv);
  if (errno == ENOENT) {  // a copy without chdqn-follow: chdqn-torch has the same commands
    program = dir + "chdqn-torch";
    execv(program.c_str(), argv);
  }
  std::fprintf(stderr, "chdqn: cannot run %s: %s\n", program.c_str(), std::strerror(errno));
  return 1;
}
