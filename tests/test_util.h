// Helpers shared by the test files: fresh temporary directories, running the `chdqn` binary
// (with resource limits where a test needs them), reading files and whole folders.
//
// CHDQN_TEST_BINARY=/path/to/chdqn in the environment runs the command-line tests against
// another binary (e.g. an older build, to show that a test fails there).
#pragma once

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <functional>
#include <thread>
#include <vector>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

namespace chdqn::test {

inline const std::string kData = CHDQN_TEST_DATA;
inline const std::string kBinary = [] {
  const char* other = std::getenv("CHDQN_TEST_BINARY");
  return other != nullptr && *other != 0 ? std::string(other) : std::string(CHDQN_BINARY);
}();

// Ends the test binary with ctest's "skipped" (exit 77, the SKIP_RETURN_CODE of the ctest
// groups whose tests can be impossible here: tests/CMakeLists.txt) after saying why. Catch2 v2
// has no skip, and a WARN and return would count as a pass. Such a test is alone in its group.
[[noreturn]] inline void skip_binary(const std::string& why) {
  std::printf("SKIPPED: %s\n", why.c_str());
  std::fflush(stdout);
  std::_Exit(77);
}

// A new empty directory under the system temp dir, removed when the object goes away.
class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    path_ = std::filesystem::temp_directory_path() /
            ("chdqn-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

inline std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs `chdqn <args>` through the shell; returns the exit status, output (stdout + stderr).
inline int run_cli(const std::string& args, std::string* output = nullptr) {
  TempDir tmp;
  const std::string out = tmp / "out.txt";
  const std::string cmd = kBinary + " " + args + " > " + out + " 2>&1";
  const int status = std::system(cmd.c_str());
  if (output != nullptr) *output = slurp(out);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// How a child process starts: limits (setrlimit before exec; -1: inherited) and signals.
struct SpawnOptions {
  int64_t file_size = -1;      // RLIMIT_FSIZE in bytes: a longer write fails with EFBIG
  int64_t address_space = -1;  // RLIMIT_AS in bytes: a safety net for tests of huge sizes
  // SIGTERM raised in the child before the exec and kept blocked across it: pending from the
  // binary's first instruction, it arrives the moment the binary unblocks it (deterministic,
  // unlike a signal timed from outside).
  bool sigterm_pending = false;
};

// Starts `chdqn args...` as a child process with output to `log`; returns its pid once the
// child has exec'd the binary (so the caller's clock and signals meet the binary, not the
// forked copy of the test).
inline pid_t spawn_cli(const std::vector<std::string>& args, const std::string& log,
                       const SpawnOptions& options = {}) {
  std::vector<char*> argv;  // built before fork: the child only makes system calls
  argv.push_back(const_cast<char*>(kBinary.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  int exec_pipe[2];
  if (::pipe2(exec_pipe, O_CLOEXEC) != 0) return -1;
  // Signals stay blocked from fork to exec: the forked copy of the test still has Catch2's
  // handlers, which must never run in it.
  sigset_t stop, old;
  sigemptyset(&stop);
  sigaddset(&stop, SIGINT);
  sigaddset(&stop, SIGTERM);
  ::pthread_sigmask(SIG_BLOCK, &stop, &old);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(exec_pipe[0]);
    for (const int sig : {SIGINT, SIGTERM, SIGSEGV, SIGABRT, SIGFPE, SIGILL})
      ::signal(sig, SIG_DFL);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    if (options.file_size >= 0) {
      const rlimit r{static_cast<rlim_t>(options.file_size),
                     static_cast<rlim_t>(options.file_size)};
      ::setrlimit(RLIMIT_FSIZE, &r);
      ::signal(SIGXFSZ, SIG_IGN);  // a write past the limit fails instead of killing the child
    }
    if (options.address_space >= 0) {
      const rlimit r{static_cast<rlim_t>(options.address_space),
                     static_cast<rlim_t>(options.address_space)};
      ::setrlimit(RLIMIT_AS, &r);
    }
    if (options.sigterm_pending) {
      sigset_t mask = old;
      sigaddset(&mask, SIGTERM);
      ::sigprocmask(SIG_SETMASK, &mask, nullptr);
      ::raise(SIGTERM);  // blocked: stays pending across the exec
    } else {
      ::sigprocmask(SIG_SETMASK, &old, nullptr);  // the binary starts with the caller's mask
    }
    ::execv(kBinary.c_str(), argv.data());
    ::_exit(127);
  }
  ::pthread_sigmask(SIG_SETMASK, &old, nullptr);
  ::close(exec_pipe[1]);
  char c;
  while (::read(exec_pipe[0], &c, 1) < 0 && errno == EINTR) {
  }  // EOF: the child has exec'd (or exited)
  ::close(exec_pipe[0]);
  return pid;
}

// Pauses a child (SIGSTOP) and waits until it has stopped; returns whether it did (false: it
// had already exited).
inline bool pause_child(pid_t pid) {
  ::kill(pid, SIGSTOP);
  int status = 0;
  ::waitpid(pid, &status, WUNTRACED);
  return WIFSTOPPED(status);
}

// Waits for a child; returns its exit code, or 128 + signal if it was killed.
inline int wait_child(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

// Polls `done` every 10 ms for up to `seconds`; returns whether it became true.
inline bool wait_for(const std::function<bool()>& done, double seconds = 60) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return done();
}

// Runs `chdqn args...` to the end; returns the exit code (128 + signal if killed) and the
// output (stdout + stderr).
inline int run_cli(const std::vector<std::string>& args, std::string* output,
                   const SpawnOptions& options = {}) {
  TempDir tmp;
  const std::string log = tmp / "out.txt";
  const int code = wait_child(spawn_cli(args, log, options));
  if (output != nullptr) *output = slurp(log);
  return code;
}

// Every file under `dir` (relative path -> content), to show that a command touched nothing.
// The lock file's content (the pid of the last writer) is left out: only its presence counts.
inline std::map<std::string, std::string> snapshot(const std::filesystem::path& dir) {
  std::map<std::string, std::string> files;
  if (!std::filesystem::exists(dir)) return files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    const std::string rel = std::filesystem::relative(e.path(), dir).string();
    if (e.is_directory()) {
      files[rel + "/"] = "";
    } else {
      files[rel] = e.path().filename() == ".lock" ? "" : slurp(e.path());
    }
  }
  return files;
}

// Non-empty lines of a text.
inline std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty()) out.push_back(line);
  }
  return out;
}

inline int count_lines(const std::filesystem::path& path) {
  const std::string s = slurp(path);
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

// A CSV file without its last column (wall_s): what must be identical between identical runs.
inline std::string without_last_column(const std::string& csv) {
  std::stringstream in(csv);
  std::string line;
  std::string out;
  while (std::getline(in, line)) {
    out += line.substr(0, line.rfind(',')) + "\n";
  }
  return out;
}

}  // namespace chdqn::test
